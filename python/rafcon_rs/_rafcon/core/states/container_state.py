"""`rafcon.core.states.container_state`: `ContainerState`, the base of the states with children. On a
container of a running machine, every change is a live edit of the machine (checked as every edit; an
invalid one raises `ValueError` and changes nothing)."""

from rafcon.core.states.state import State


class ContainerState(State):
    __slots__ = ()

    @property
    def states(self):
        """The children by id, as they are now (edits included)."""
        return self._states()

    @property
    def transitions(self):
        return self._transitions()

    @property
    def data_flows(self):
        return self._data_flows()

    @property
    def scoped_variables(self):
        return self._scoped_variables()

    @property
    def scoped_data(self):
        """The container's scoped data as it is now: `str(port id) + state id` → `ScopedData` (read from the
        in-memory execution history; empty when it is off)."""
        return self._scoped_data()

    @property
    def start_state_id(self):
        return self._start_state_id()

    def get_start_state(self, set_final_outcome=False):
        sid = self.start_state_id
        if sid is None or sid == self.state_id:
            return None
        return self.states.get(sid)

    def add_state(self, state, storage_load=False):
        """Adds a state made with the state classes (`ExecutionState(...)`, `LibraryState(...)`, ...) and
        returns its id."""
        return self._add_state(state)

    def remove_state(self, state_id, recursive=True, force=False, destroy=True):
        self._remove_state(state_id)

    def add_transition(self, from_state_id, from_outcome, to_state_id, to_outcome, transition_id=None):
        """Adds a transition and returns its id: `from_state_id`/`from_outcome` None make it the start
        transition; `to_state_id` None (or this container's id) leads to this container's outcome."""
        return self._add_transition(from_state_id, from_outcome, to_state_id, to_outcome, transition_id)

    def remove_transition(self, transition_id, destroy=True):
        self._remove_transition(transition_id)

    def add_data_flow(self, from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id=None):
        return self._add_data_flow(from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id)

    def remove_data_flow(self, data_flow_id, destroy=True):
        self._remove_data_flow(data_flow_id)

    def set_start_state(self, state):
        state_id = state.state_id if isinstance(state, State) else state
        for tid, t in list(self.transitions.items()):
            if t.from_state is None:
                self.remove_transition(tid)
        if state_id is not None:
            self.add_transition(None, None, state_id, None)
