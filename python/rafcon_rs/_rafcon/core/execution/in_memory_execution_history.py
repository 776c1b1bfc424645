"""`rafcon.core.execution.in_memory_execution_history`: `InMemoryExecutionHistory`, the items of one run in
the order they were written (a concurrency state's branches in its `ConcurrencyItem`'s
`execution_histories`). Filled from rafcon-rs's records of the run when it is first read."""

from collections.abc import Iterable, Sized

from rafcon.core.execution.base_execution_history import BaseExecutionHistory


class InMemoryExecutionHistory(BaseExecutionHistory, Iterable, Sized):
    def __init__(self, initial_prev=None, root_state_name="", consumer_manager=None):
        BaseExecutionHistory.__init__(self, initial_prev, root_state_name, consumer_manager)
        self._history_items = []
        self._execution = None
        self._machine = None
        self._complete = False
        self._ended = False
        self.destroyed = False

    def _attach(self, execution, machine):
        """This history is the one of `execution`, a run of `machine`."""
        self._execution = execution
        self._machine = machine

    def _run_ended(self):
        """The run has ended: its records (kept by the run itself) are read when the history is first read."""
        self._ended = True

    def _items(self):
        if self._execution is not None and not self._complete:
            from rafcon_rs import _history
            # whether the run had ended is asked before its records are read: that read then has them all
            finished = self._ended or self._execution.finished
            self._history_items = _history.items_of(self._execution, self._machine, self)
            self._complete = finished
        return self._history_items

    def destroy(self):
        self.destroyed = True
        self._history_items = []
        self._execution = None
        self.initial_prev = None

    def shutdown(self):
        pass

    def __iter__(self):
        return iter(self._items())

    def __len__(self):
        return len(self._items())

    def __getitem__(self, index):
        return self._items()[index]

    def get_last_history_item(self):
        items = self._items()
        return items[-1] if items else None

    def pop_last_item(self):
        items = self._items()
        return items.pop() if items else None
