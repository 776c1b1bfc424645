"""`rafcon.core.execution.execution_engine`: the engine controls a script may call, acting on the machine
whose state calls them, as the debugger's and the server's controls do: `pause()` holds every container at
its next decision point until a `start()`/resume (from another script, `rafcon debug` or the GUI); `stop()`
preempts the machine (preemption handlers run); `step_mode()` holds and waits for step commands.

Starting or stepping *another* machine from a script, and the step commands themselves, are not offered:
they raise `RuntimeError` naming the call."""

from rafcon_rs import _native
from rafcon.core.execution.execution_status import ExecutionStatus, StateMachineExecutionStatus


def _control(command):
    if not _native.control_machine(command):
        raise RuntimeError("state_machine_execution_engine.%s() needs a running state machine: call it from a "
                           "state's script" % command)


class ExecutionEngine(object):
    def __init__(self):
        self._status = ExecutionStatus()

    @property
    def status(self):
        return self._status

    def pause(self):
        _control("pause")

    def start(self, state_machine_id=None, start_state_path=None):
        """Resumes the calling state's machine (RAFCON's `start` while it runs)."""
        if start_state_path is not None:
            raise RuntimeError("state_machine_execution_engine.start(start_state_path=...) is not available to "
                               "scripts in rafcon-rs")
        _control("start")

    def step_mode(self, state_machine_id=None):
        _control("step_mode")

    def stop(self):
        _control("stop")

    def finished_or_stopped(self):
        mode = self._status.execution_mode
        return mode in (StateMachineExecutionStatus.STOPPED, StateMachineExecutionStatus.FINISHED)

    def _unavailable(self, name):
        raise RuntimeError("state_machine_execution_engine.%s() is not available to scripts in rafcon-rs: use "
                           "`rafcon debug` or the GUI to step" % name)

    def step_into(self):
        self._unavailable("step_into")

    def step_over(self):
        self._unavailable("step_over")

    def step_out(self):
        self._unavailable("step_out")

    def backward_step(self):
        self._unavailable("backward_step")

    def run_to_selected_state(self, path, state_machine_id=None):
        self._unavailable("run_to_selected_state")

    def join(self, timeout=None):
        raise RuntimeError("state_machine_execution_engine.join() from a script would wait for its own end")
