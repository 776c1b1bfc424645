"""`rafcon.core.execution.execution_status`: the engine's modes (spec 5.14) and `ExecutionStatus`, whose
`execution_mode` is read from the engine when asked."""

from enum import Enum
from threading import Condition

StateMachineExecutionStatus = Enum("STATE_MACHINE_EXECUTION_STATUS",
                                   "STARTED STOPPED PAUSED FINISHED "
                                   "STEP_MODE FORWARD_INTO FORWARD_OVER FORWARD_OUT "
                                   "BACKWARD RUN_TO_SELECTED_STATE RUN_SELECTED_STATE "
                                   "RUN_ONLY_SELECTED_STATE")


class CustomCondition(Condition):
    def get_number_of_waiting_threads(self):
        return len(self._waiters)


class ExecutionStatus(object):
    """The engine's status. Made by the execution engine (`engine`) its mode is the engine's; made on its
    own it holds the mode given."""

    def __init__(self, execution_mode=None, engine=None):
        self._fixed = execution_mode
        self._engine = engine
        self.execution_condition_variable = CustomCondition()

    @property
    def execution_mode(self):
        if self._engine is not None:
            return self._engine._current_mode()
        if self._fixed is not None:
            return self._fixed
        from rafcon_rs import _native
        mode = _native.machine_mode()
        return StateMachineExecutionStatus[mode] if mode else StateMachineExecutionStatus.STOPPED

    @execution_mode.setter
    def execution_mode(self, execution_mode):
        if execution_mode is not None and not isinstance(execution_mode, StateMachineExecutionStatus):
            raise TypeError("execution_mode must be of type StateMachineExecutionStatus")
        if self._engine is not None:
            self._engine._mode = execution_mode
        else:
            self._fixed = execution_mode
