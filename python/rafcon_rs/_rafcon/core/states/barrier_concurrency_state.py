"""`rafcon.core.states.barrier_concurrency_state`: `BarrierConcurrencyState` and its `DeciderState`, with
the decider's view of the children (spec 4.4 decider extras). A child added to a barrier state gets a
transition from each of its outcomes to the decider, as in RAFCON."""

from rafcon.core.script import DEFAULT_SCRIPT
from rafcon.core.states.concurrency_state import ConcurrencyState
from rafcon.core.states.execution_state import ExecutionState

UNIQUE_DECIDER_STATE_ID = "unique_decider_state_id"


class BarrierConcurrencyState(ConcurrencyState):
    __slots__ = ()
    _kind = "BarrierConcurrencyState"

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, states=None, transitions=None, data_flows=None, start_state_id=None,
                 scoped_variables=None, decider_state=None, load_from_storage=False, safe_init=True):
        self._make(type(self)._kind, name, state_id, DEFAULT_SCRIPT)
        self._take_elements(input_data_ports, output_data_ports, outcomes)
        states = dict(states or {})
        if decider_state is not None:
            if isinstance(decider_state, DeciderState):
                states[UNIQUE_DECIDER_STATE_ID] = decider_state
        decider = states.pop(UNIQUE_DECIDER_STATE_ID, None)
        if decider is not None:
            self._remove_state(UNIQUE_DECIDER_STATE_ID)
            decider._set_state_id(UNIQUE_DECIDER_STATE_ID)
            ConcurrencyState.add_state(self, decider)
        self._take_children(states, transitions, data_flows, start_state_id, scoped_variables)
        if decider is None:
            # RAFCON makes the decider with DeciderState(): its outcomes in a new state's order
            self.states[UNIQUE_DECIDER_STATE_ID]._outcome_order = [0, -1, -2]

    def add_state(self, state, storage_load=False):
        """Adds a child and connects each of its outcomes (but aborted and preempted) to the decider."""
        state_id = ConcurrencyState.add_state(self, state)
        if state_id != UNIQUE_DECIDER_STATE_ID:
            # RAFCON compat: the decider's transitions are numbered as RAFCON numbers them (its counter).
            automatic = [(tid, t.from_outcome) for tid, t in self.transitions.items()
                         if t.from_state == state_id and t.to_state == UNIQUE_DECIDER_STATE_ID]
            for tid, _ in automatic:
                self._remove_transition(tid)
            for o_id in self.states[state_id].outcomes:
                if o_id not in (-1, -2):
                    self.add_transition(state_id, o_id, UNIQUE_DECIDER_STATE_ID, None)
        return state_id

    def remove_state(self, state_id, recursive=True, force=False, destroy=True):
        if state_id == UNIQUE_DECIDER_STATE_ID and force is False:
            raise AttributeError("You are not allowed to delete the decider state.")
        return ConcurrencyState.remove_state(self, state_id, recursive=recursive, force=force, destroy=destroy)


class DeciderState(ExecutionState):
    """`self` of a barrier's decider: the children's final outcomes and errors, in the order they finished."""

    __slots__ = ()

    _kind = "DeciderState"

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, path=None, filename=None, safe_init=True):
        ExecutionState.__init__(self, name, state_id if state_id is not None else UNIQUE_DECIDER_STATE_ID,
                                input_data_ports, output_data_ports, income, outcomes)

    @property
    def final_outcomes_dict(self):
        """Child id → (name, Outcome)."""
        return {sid: (name, outcome) for sid, name, outcome, _ in self._decider_results()}

    @property
    def child_errors(self):
        """Child id → (name, error) of the children that aborted with an error."""
        return {sid: (name, error) for sid, name, _, error in self._decider_results() if error is not None}

    def get_outcome_for_state_name(self, name):
        for _, child, outcome, _ in self._decider_results():
            if child == name:
                return outcome
        return None

    def get_outcome_for_state_id(self, state_id):
        for sid, _, outcome, _ in self._decider_results():
            if sid == state_id:
                return outcome
        return None

    def get_errors_for_state_name(self, name):
        for _, child, _, error in self._decider_results():
            if child == name:
                return error
        return None

    def get_errors_for_state_id(self, state_id):
        for sid, _, _, error in self._decider_results():
            if sid == state_id:
                return error
        return None
