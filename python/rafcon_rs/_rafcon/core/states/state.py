"""`rafcon.core.states.state`: `State`, the base of every state class.

A `State` object is one of three things (the Rust base `StateCore` holds which):
* `self` of a running script — its flags, waits, inputs and outputs are those of that run;
* another state of a running machine (`self.parent`, `get_previously_executed_state()`,
  `self.parent.states[...]`) — read from the machine as it is now; containers can be changed
  (`add_state`, `add_transition`, ...), each change a live edit of the machine;
* a state of a machine a program builds, loads, edits, saves and runs (`ExecutionState("name")`,
  `storage.load_state_machine_from_path(...)`): every change is an edit of that machine, checked by the
  model's rules (an invalid one raises RAFCON's exception and changes nothing).

The methods take RAFCON's arguments and raise RAFCON's exception classes; the messages are rafcon-rs's and
name the state.
"""

from enum import Enum

from rafcon_rs import _native
from rafcon.core.id_generator import generate_data_port_id, generate_outcome_id, generate_state_name_id, \
    state_id_generator
from rafcon.core.state_elements.logical_port import Income, Outcome
from rafcon.core.state_elements.state_element import ComparedByText, StateElement
from rafcon.utils import log

logger = log.get_logger(__name__)

StateType = Enum("STATE_TYPE", "EXECUTION HIERARCHY BARRIER_CONCURRENCY PREEMPTION_CONCURRENCY LIBRARY DECIDER_STATE")
StateExecutionStatus = Enum("STATE_EXECUTION_STATE", "INACTIVE ACTIVE EXECUTE_CHILDREN WAIT_FOR_NEXT_STATE")

PATH_SEPARATOR = "/"

_core_name = _native.StateCore.name
_core_state_id = _native.StateCore.state_id
_core_description = _native.StateCore.description
_core_semantic_data = _native.StateCore.semantic_data
_core_outcomes = _native.StateCore.outcomes
_core_inputs = _native.StateCore.input_data_ports
_core_outputs = _native.StateCore.output_data_ports
_core_parent = _native.StateCore.parent


class _Elements(dict):
    """A state's elements by id (outcomes, ports, children, connections) as they are now. RAFCON hands out the
    state's own dict, which sees what is added later; this copy looks a key it lacks up again (`d[key]`,
    `key in d`, `d.get(key)`), so that `state.outcomes[state.add_outcome("x")]` (the dict is taken before the
    call) finds the new element."""

    __slots__ = ("_reread",)

    def __init__(self, items, reread):
        dict.__init__(self, items)
        self._reread = reread

    def __missing__(self, key):
        fresh = self._reread()
        if key in fresh:
            return fresh[key]
        raise KeyError(key)

    def __contains__(self, key):
        return dict.__contains__(self, key) or key in self._reread()

    def get(self, key, default=None):
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        return self._reread().get(key, default)


def check_name(name):
    """RAFCON's rules for a state name (`ValueError`, `TypeError`)."""
    if name is not None:
        if PATH_SEPARATOR in name:
            raise ValueError("Name must not include the \"" + PATH_SEPARATOR + "\" character")
        if not isinstance(name, str):
            raise TypeError("Name must be a string")
        if len(name) < 1:
            raise ValueError("Name must have at least one character")


def _port_type(data_type):
    """A port type argument as the model takes it: a type (None is NoneType, as in RAFCON) or its name."""
    from rafcon.utils import type_helpers
    if data_type is None:
        return type(None)
    try:
        return type_helpers.convert_string_to_type(data_type)
    except ValueError as e:
        raise ValueError("Could not change data type to '{0}': {1}".format(data_type, e))


class State(ComparedByText, _native.StateCore):
    """The members every state has."""

    # The attribute dict and weak references come from StateCore (made only when used: a `self` is made for
    # every run); every state class declares empty slots so that Python adds no dict of its own.
    __slots__ = ()

    # the model's state type this class makes (None: abstract)
    _kind = None
    _state_element_attrs = ["income", "outcomes", "input_data_ports", "output_data_ports"]

    def __new__(cls, *args, **kwargs):
        return _native.StateCore.__new__(cls)

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, parent=None, safe_init=True):
        kind = type(self)._kind
        if kind is None:
            raise TypeError("%s cannot be instantiated: make one of its subclasses" % type(self).__name__)
        self._make(kind, name, state_id, None)
        self._take_elements(input_data_ports, output_data_ports, outcomes)

    def _make(self, kind, name, state_id, script):
        if name is None:
            name = "{} {}".format(type(self).__name__, generate_state_name_id())
        name = str(name) if isinstance(name, (int, float)) else name
        check_name(name)
        if state_id is None:
            state_id = state_id_generator()
        elif isinstance(state_id, int) and not isinstance(state_id, bool):
            state_id = str(state_id)  # RAFCON keeps any id; rafcon-rs's ids are strings
        self._new_state(kind, name, state_id, script)
        # RAFCON compat: a new state's outcomes dict is {0: success} with aborted and preempted added after
        # it; outcomes added later come last (a loaded state's are in id order, as its file).
        self._outcome_order = [0, -1, -2]

    def _take_elements(self, input_data_ports, output_data_ports, outcomes):
        for ports, kind in ((input_data_ports, "input"), (output_data_ports, "output")):
            if ports is None:
                continue
            if not isinstance(ports, dict):
                raise TypeError("%s_data_ports must be of type dict" % kind)
            for port_id, port in ports.items():
                if port_id != port.data_port_id:
                    raise AttributeError("The key of the %s dictionary and the id of the data port do not match" % kind)
                self._add_port(kind, port.name, _port_type(port.data_type), port.default_value, port.data_port_id)
        if outcomes is not None:
            self._replace_outcomes(outcomes)

    def _replace_outcomes(self, outcomes):
        if not isinstance(outcomes, dict):
            raise TypeError("outcomes must be of type dict")
        if [o for o in outcomes.values() if not isinstance(o, Outcome)]:
            raise TypeError("element of outcomes must be of type Outcome")
        if [k for k, o in outcomes.items() if k != o.outcome_id]:
            raise AttributeError("The key of the outcomes dictionary and the id of the outcome do not match")
        self._set_outcomes([(o.outcome_id, o.name) for o in outcomes.values() if o.outcome_id not in (-1, -2)])
        order = list(outcomes.keys())
        self._outcome_order = order + [i for i in (-1, -2) if i not in order]

    # ------------------------------------------------------------------------------------------ text

    def __str__(self):
        return "{2} with name '{0}' and id '{1}'".format(self.name, self.state_id, type(self).__name__)

    def __repr__(self):
        return "<%s>" % self

    def __contains__(self, item):
        if not isinstance(item, StateElement):
            return False
        return item in self.outcomes.values() or item in self.input_data_ports.values() \
            or item in self.output_data_ports.values()

    def __lt__(self, other):
        if isinstance(other, State):
            return self.state_id < other.state_id
        return NotImplemented

    def id(self):
        return self

    # ------------------------------------------------------------------------------------------ fields

    @property
    def name(self):
        return _core_name.__get__(self)

    @name.setter
    def name(self, name):
        check_name(name)
        self._set_name(name)

    @property
    def state_id(self):
        return _core_state_id.__get__(self)

    @property
    def core_element_id(self):
        return self.state_id

    @property
    def description(self):
        return _core_description.__get__(self)

    @description.setter
    def description(self, description):
        if description is not None and not isinstance(description, str):
            raise TypeError("Description must be a string")
        self._set_description(description if description else None)

    @property
    def semantic_data(self):
        return _core_semantic_data.__get__(self)

    @semantic_data.setter
    def semantic_data(self, semantic_data):
        if not isinstance(semantic_data, dict):
            raise TypeError("semantic_data must be of type Vividict or dict")
        self._set_semantic_data(semantic_data)

    @property
    def outcomes(self):
        outcomes = _core_outcomes.__get__(self)
        order = self.__dict__.get("_outcome_order")
        if order is None:
            return _Elements(outcomes, lambda: _core_outcomes.__get__(self))
        ordered = {i: outcomes[i] for i in order if i in outcomes}
        for i, o in outcomes.items():
            if i not in ordered:
                ordered[i] = o
        return _Elements(ordered, lambda: _core_outcomes.__get__(self))

    @outcomes.setter
    def outcomes(self, outcomes):
        self._replace_outcomes(outcomes)

    @property
    def input_data_ports(self):
        return _Elements(_core_inputs.__get__(self), lambda: _core_inputs.__get__(self))

    @input_data_ports.setter
    def input_data_ports(self, ports):
        self._replace_ports("input", ports)

    @property
    def output_data_ports(self):
        return _Elements(_core_outputs.__get__(self), lambda: _core_outputs.__get__(self))

    @output_data_ports.setter
    def output_data_ports(self, ports):
        self._replace_ports("output", ports)

    def _replace_ports(self, kind, ports):
        if not isinstance(ports, dict):
            raise TypeError("%s_data_ports must be of type dict" % kind)
        current = self.input_data_ports if kind == "input" else self.output_data_ports
        for port_id in list(current):
            self._remove_port(kind, port_id)
        for port_id, port in ports.items():
            self._add_port(kind, port.name, _port_type(port.data_type), port.default_value, port_id)

    @property
    def income(self):
        return Income._make(self)

    @property
    def parent(self):
        return _core_parent.__get__(self)

    @parent.setter
    def parent(self, parent):
        from rafcon.core.state_machine import StateMachine
        if parent is not None and not isinstance(parent, (State, StateMachine)):
            raise TypeError("parent must be of type State or StateMachine or None")
        # The parent of a state is the container that holds it: set by add_state / StateMachine(root).

    @property
    def state_execution_status(self):
        return StateExecutionStatus[self._status()]

    @property
    def active(self):
        return self.state_execution_status is not StateExecutionStatus.INACTIVE

    @property
    def is_root_state_of_library(self):
        from rafcon.core.states.library_state import LibraryState
        return isinstance(self.parent, LibraryState)

    def get_next_upper_library_root_state(self):
        from rafcon.core.state_machine import StateMachine
        state = self
        while state is not None and not isinstance(state, StateMachine):
            if state.is_root_state_of_library:
                return state
            state = state.parent
        return None

    def get_uppermost_library_root_state(self):
        found = None
        state = self
        from rafcon.core.state_machine import StateMachine
        while state is not None and not isinstance(state, StateMachine):
            if state.is_root_state_of_library:
                found = state
            state = state.parent
        return found

    @property
    def marked_dirty(self):
        return False

    # ------------------------------------------------------------------------------------------ outcomes

    def add_outcome(self, name, outcome_id=None):
        """Adds an outcome and returns its id (the smallest free one if not given); `ValueError` if the name
        is taken; an id that is taken is logged and gives `None`, as in RAFCON."""
        outcomes = self.outcomes
        if outcome_id is None:
            outcome_id = generate_outcome_id(list(outcomes.keys()))
        if outcome_id in outcomes:
            logger.error("Two outcomes cannot have the same outcome_ids")
            return None
        if not isinstance(name, str):
            raise TypeError("name must be of type str")
        added = self._add_outcome(name, outcome_id)
        order = self.__dict__.get("_outcome_order")
        if order is not None:
            order.append(added)
        return added

    def remove_outcome(self, outcome_id, force=False, destroy=True):
        """Removes an outcome with the transitions through it; `AttributeError` if it does not exist or is
        `aborted`/`preempted` (unless `force`)."""
        outcomes = self.outcomes
        if outcome_id not in outcomes:
            raise AttributeError("There is no outcome_id %s" % str(outcome_id))
        if not force and outcome_id in (-1, -2):
            raise AttributeError("You cannot remove the outcomes with id -1 or -2 as a state must always be able"
                                 "to return aborted or preempted")
        self._remove_outcome(outcome_id)
        order = self.__dict__.get("_outcome_order")
        if order is not None and outcome_id in order:
            order.remove(outcome_id)
        removed = outcomes[outcome_id]
        removed.parent = None
        return removed

    # ------------------------------------------------------------------------------------------ data ports

    def _new_port(self, kind, cls, name, data_type, default_value, data_port_id, used_ids):
        # RAFCON's checks of the port itself, in its order
        if not isinstance(name, str):
            raise TypeError("Name must be a string")
        if len(name) < 1:
            raise ValueError("Name cannot be empty")
        data_type = _port_type(data_type)
        from rafcon.core.state_elements.data_port import check_default_value
        default_value = check_default_value(default_value, data_type)
        if data_port_id is None:
            data_port_id = generate_data_port_id(used_ids)
        return self._add_port(kind, name, data_type, default_value, data_port_id)

    def add_input_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
        """Adds an input port and returns its id; `ValueError` if the name is taken, `TypeError` for a default
        of another type, `AttributeError` for a string default that does not convert."""
        from rafcon.core.state_elements.data_port import InputDataPort
        return self._new_port("input", InputDataPort, name, data_type, default_value, data_port_id,
                              self.get_data_port_ids())

    def add_output_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
        from rafcon.core.state_elements.data_port import OutputDataPort
        return self._new_port("output", OutputDataPort, name, data_type, default_value, data_port_id,
                              self.get_data_port_ids())

    def remove_input_data_port(self, data_port_id, force=False, destroy=True):
        ports = self.input_data_ports
        if data_port_id not in ports:
            raise AttributeError("input data port with name %s does not exit" % data_port_id)
        self._remove_port("input", data_port_id)
        removed = ports[data_port_id]
        removed.parent = None
        return removed

    def remove_output_data_port(self, data_port_id, force=False, destroy=True):
        ports = self.output_data_ports
        if data_port_id not in ports:
            raise AttributeError("output data port with name %s does not exit" % data_port_id)
        self._remove_port("output", data_port_id)
        removed = ports[data_port_id]
        removed.parent = None
        return removed

    def remove_data_flows_with_data_port_id(self, data_port_id):
        parent = self.parent
        if self.is_root_state or parent is None:
            return
        for df_id, df in list(parent.data_flows.items()):
            if (df.from_state == self.state_id and df.from_key == data_port_id) or \
                    (df.to_state == self.state_id and df.to_key == data_port_id):
                parent.remove_data_flow(df_id)

    def remove(self, state_element, recursive=True, force=False, destroy=True):
        from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
        if isinstance(state_element, Income):
            if not force:
                raise AttributeError("The income of a state cannot be removed")
            return None
        if isinstance(state_element, Outcome):
            return self.remove_outcome(state_element.outcome_id, force=force, destroy=destroy)
        if isinstance(state_element, InputDataPort):
            return self.remove_input_data_port(state_element.data_port_id, force, destroy=destroy)
        if isinstance(state_element, OutputDataPort):
            return self.remove_output_data_port(state_element.data_port_id, force, destroy=destroy)
        raise ValueError("Cannot remove state_element with invalid type")

    def get_io_data_port_id_from_name_and_type(self, name, data_port_type, throw_exception=True):
        from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
        if data_port_type is InputDataPort:
            for port_id, port in self.input_data_ports.items():
                if port.name == name:
                    return port_id
            if throw_exception:
                raise AttributeError("Name '{0}' is not in input_data_ports".format(name))
            return False
        elif data_port_type is OutputDataPort:
            for port_id, port in self.output_data_ports.items():
                if port.name == name:
                    return port_id
            # 'error' is the automatic output of a failed state and has no id
            if name == "error":
                return None
            if throw_exception:
                raise AttributeError("Name '{0}' is not in output_data_ports".format(name))
            return False
        if throw_exception is False:
            return True
        return None

    def get_data_port_by_id(self, data_port_id):
        for ports in (self.input_data_ports, self.output_data_ports):
            if data_port_id in ports:
                return ports[data_port_id]
        return None

    def get_data_port_ids(self):
        return list(self.input_data_ports) + list(self.output_data_ports)

    # ------------------------------------------------------------------------------------------ misc

    def change_state_id(self, state_id=None):
        """Gives the state a new id (a random one if none is given; one its parent does not use)."""
        if state_id is None:
            state_id = state_id_generator(used_state_ids=[self.state_id])
        parent = self.parent
        if not self.is_root_state and not self.is_root_state_of_library and isinstance(parent, State):
            used = list(parent.states.keys()) + [parent.state_id, self.state_id]
            if state_id in used:
                state_id = state_id_generator(used_state_ids=used)
        self._set_state_id(state_id)

    def get_storage_path(self, appendix=None):
        from rafcon.core.storage import storage
        identifier = storage.get_storage_id_for_state(self)
        if not self.is_root_state and isinstance(self.parent, State):
            return self.parent.get_storage_path(identifier if appendix is None else identifier + "/" + appendix)
        return "" if appendix is None else appendix

    def get_states_statistics(self, hierarchy_level):
        return 1, hierarchy_level + 1

    def get_number_of_transitions(self):
        return 0

    def get_number_of_data_flows(self):
        return 0

    def get_semantic_data(self, path_as_list):
        target = self.semantic_data
        for i, element in enumerate(path_as_list):
            if element in target:
                target = target[element]
            else:
                raise KeyError("The state with name {1} and id {2} holds no semantic data with path {0}.".format(
                    path_as_list[:i + 1], self.name, self.state_id))
        return target

    def add_semantic_data(self, path_as_list, value, key):
        assert isinstance(key, str)
        data = self.semantic_data
        target = data
        for i, element in enumerate(path_as_list):
            if element in target:
                target = target[element]
            else:
                raise KeyError("The state with name {1} and id {2} holds no semantic data with path {0}.".format(
                    path_as_list[:i + 1], self.name, self.state_id))
        target[key] = value
        self._set_semantic_data(data)
        return path_as_list + [key]

    def remove_semantic_data(self, path_as_list):
        if len(path_as_list) == 0:
            raise AttributeError("The argument path_as_list is empty but but the method remove_semantic_data needs a "
                                 "valid path to remove a vividict item.")
        data = self.semantic_data
        target = data
        for element in path_as_list[:-1]:
            target = target[element]
        removed = target[path_as_list[-1]]
        del target[path_as_list[-1]]
        self._set_semantic_data(data)
        return removed

    def get_temp_file_system_path(self):
        import os
        from rafcon.utils.constants import RAFCON_TEMP_PATH_STORAGE
        return os.path.join(RAFCON_TEMP_PATH_STORAGE, self.get_storage_path())

    def destroy(self, recursive=True):
        """Nothing to free: the model's data goes with the machine."""
