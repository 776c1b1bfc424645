"""`rafcon.core.execution.execution_status`: the engine's modes (spec 5.14)."""

from enum import Enum

StateMachineExecutionStatus = Enum("STATE_MACHINE_EXECUTION_STATUS",
                                   "STARTED STOPPED PAUSED FINISHED "
                                   "STEP_MODE FORWARD_INTO FORWARD_OVER FORWARD_OUT "
                                   "BACKWARD RUN_TO_SELECTED_STATE RUN_SELECTED_STATE "
                                   "RUN_ONLY_SELECTED_STATE")


class ExecutionStatus(object):
    """The engine's status: `execution_mode`, read when asked."""

    def __init__(self, execution_mode=None):
        self._fixed = execution_mode

    @property
    def execution_mode(self):
        if self._fixed is not None:
            return self._fixed
        from rafcon_rs import _native
        mode = _native.machine_mode()
        return StateMachineExecutionStatus[mode] if mode else StateMachineExecutionStatus.STOPPED
