"""`rafcon.core.execution.execution_history_items`: RAFCON's in-memory execution history items, made from
rafcon-rs's records of a run: `StateMachineStartItem`, `CallItem`, `ReturnItem`, `ConcurrencyItem`, linked
by `prev`/`next`, each with its `state_reference` (the state object), `path`, `timestamp`, `run_id`,
`call_type` and `to_dict()` with RAFCON's keys."""

import copy
import json
import os
import pickle
from enum import Enum

from rafcon.core.id_generator import history_item_id_generator

CallType = Enum("METHOD_NAME", "EXECUTE CONTAINER")


class HistoryItem(object):
    def __init__(self, state, run_id, timestamp=None, path=None):
        self._state_reference = state
        self.path = path if path is not None else (state.get_path() if state is not None else "")
        self.timestamp = timestamp
        self.run_id = run_id
        self._prev = None
        self._next = None
        self.history_item_id = history_item_id_generator()
        self.state_type = type(state).__name__ if state is not None else None

    def destroy(self):
        self._state_reference = None
        self._prev = None
        self._next = None

    @property
    def prev(self):
        return self._prev

    @prev.setter
    def prev(self, prev):
        if not isinstance(prev, HistoryItem) and prev is not None:
            raise TypeError("prev must be of type HistoryItem")
        self._prev = prev

    @property
    def next(self):
        return self._next

    @next.setter
    def next(self, next):
        if not isinstance(next, HistoryItem) and next is not None:
            raise TypeError("next must be of type HistoryItem")
        self._next = next

    @property
    def state_reference(self):
        return self._state_reference

    def __str__(self):
        return "HistoryItem with reference state name %s (time: %s)" % (self.state_reference.name, self.timestamp)

    def to_dict(self, pickled=True):
        from rafcon.core.states.library_state import LibraryState
        state = self._state_reference
        record = dict()
        record["path"] = state.get_path()
        record["path_by_name"] = state.get_path(by_name=True)
        record["state_type"] = type(state).__name__
        if isinstance(state, LibraryState):
            record["is_library"] = True
            record["library_state_name"] = state.state_copy.name
            record["library_name"] = state.library_name
            record["library_path"] = state.library_path
            target = state.state_copy
        else:
            record["is_library"] = False
            record["library_state_name"] = None
            record["library_name"] = None
            record["library_path"] = None
            target = state
        record["state_name"] = state.name
        record["timestamp"] = self.timestamp
        record["run_id"] = self.run_id
        record["history_item_id"] = self.history_item_id
        semantic = {}
        for k, v in target.semantic_data.items():
            try:
                semantic[k] = pickle.dumps(v) if pickled else json.dumps(v)
            except Exception as e:
                semantic["!" + k] = (str(e), str(v))
        record["semantic_data"] = semantic
        record["description"] = target.description
        record["prev_history_item_id"] = self.prev.history_item_id if self.prev is not None else None
        record["item_type"] = self.__class__.__name__
        return record


class StateMachineStartItem(HistoryItem):
    def __init__(self, state_machine, run_id, timestamp=None):
        HistoryItem.__init__(self, state_machine.root_state, run_id, timestamp)
        self.sm_dict = state_machine.to_dict()
        self.prev = None
        self.os_environment = dict(os.environ)

    def __str__(self):
        return "StateMachineStartItem (time: {})".format(self.timestamp)

    def to_dict(self, pickled=True):
        record = HistoryItem.to_dict(self, pickled=pickled)
        record.update(self.sm_dict)
        record["call_type"] = "EXECUTE"
        record["state_name"] = "StateMachineStartItem"
        record["state_type"] = "StateMachine"
        record["path"] = ""
        record["path_by_name"] = ""
        record["os_environment"] = self.os_environment
        record["prev_history_item_id"] = self.prev.history_item_id if self.prev is not None else None
        return record


class ScopedDataItem(HistoryItem):
    def __init__(self, state, call_type, scoped_data, child_state_input_output_data, run_id, timestamp=None,
                 path=None):
        HistoryItem.__init__(self, state, run_id, timestamp, path)
        self.call_type_str = call_type.name
        self.call_type = call_type
        self.scoped_data = scoped_data if scoped_data is not None else {}
        self.child_state_input_output_data = child_state_input_output_data

    def to_dict(self, pickled=True):
        record = HistoryItem.to_dict(self, pickled=pickled)
        scoped = {}
        for k, v in self.scoped_data.items():
            name, value = (v.name, v.value) if hasattr(v, "value") else (k, v)
            try:
                scoped[name] = pickle.dumps(value) if pickled else json.dumps(value)
            except Exception as e:
                scoped["!" + name] = (str(e), str(value))
        record["scoped_data"] = scoped
        data = {}
        for k, v in self.child_state_input_output_data.items():
            try:
                data[k] = pickle.dumps(v) if pickled else json.dumps(v)
            except Exception as e:
                data["!" + k] = (str(e), str(v))
        record["input_output_data"] = data
        record["call_type"] = self.call_type_str
        return record

    def __str__(self):
        return "SingleItem %s" % HistoryItem.__str__(self)


class CallItem(ScopedDataItem):
    def __init__(self, state, call_type, scoped_data, input_data, run_id, timestamp=None, path=None):
        ScopedDataItem.__init__(self, state, call_type, scoped_data, input_data, run_id, timestamp, path)
        self.outcome = None

    def __str__(self):
        return "CallItem %s" % ScopedDataItem.__str__(self)


class ReturnItem(ScopedDataItem):
    def __init__(self, state, call_type, scoped_data, output_data, run_id, outcome=None, timestamp=None, path=None):
        ScopedDataItem.__init__(self, state, call_type, scoped_data, output_data, run_id, timestamp, path)
        self.outcome = outcome

    def __str__(self):
        return "ReturnItem %s" % ScopedDataItem.__str__(self)

    def to_dict(self, pickled=True):
        record = ScopedDataItem.to_dict(self, pickled=pickled)
        if self.outcome is not None:
            record["outcome_name"] = self.outcome.name
            record["outcome_id"] = self.outcome.outcome_id
        else:
            record["outcome_name"] = "None"
            record["outcome_id"] = -1
        return record


class ConcurrencyItem(HistoryItem):
    def __init__(self, container_state, number_concurrent_threads, run_id, consumer_manager=None, timestamp=None,
                 path=None):
        HistoryItem.__init__(self, container_state, run_id, timestamp, path)
        from rafcon.core.execution.in_memory_execution_history import InMemoryExecutionHistory
        self.execution_histories = [InMemoryExecutionHistory(initial_prev=self)
                                    for _ in range(number_concurrent_threads)]

    def __str__(self):
        return "ConcurrencyItem %s" % HistoryItem.__str__(self)

    def to_dict(self, pickled=True):
        record = HistoryItem.to_dict(self, pickled=pickled)
        record["call_type"] = "CONTAINER"
        return record

    def destroy(self):
        for h in self.execution_histories:
            h.destroy()
        HistoryItem.destroy(self)
