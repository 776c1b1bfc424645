"""`rafcon.core.states.barrier_concurrency_state`: `BarrierConcurrencyState` and its `DeciderState`, with
the decider's view of the children (spec 4.4 decider extras)."""

from rafcon.core.states.concurrency_state import ConcurrencyState
from rafcon.core.states.execution_state import ExecutionState

UNIQUE_DECIDER_STATE_ID = "unique_decider_state_id"


class BarrierConcurrencyState(ConcurrencyState):
    __slots__ = ()
    _kind = "BarrierConcurrencyState"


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
