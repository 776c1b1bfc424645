"""`rafcon.core.execution.execution_engine`: `ExecutionEngine`, RAFCON's `state_machine_execution_engine`.

From a program it runs the state machine manager's active machine with rafcon-rs's engine: `start`,
`pause`, `stop`, `join`, the steps (`step_mode`, `step_into`, `step_over`, `step_out`, `backward_step`),
`run_to_selected_state`, `run_selected_state`, `run_only_selected_state`, `execute_state_machine_from_path`,
`status.execution_mode`, `finished_or_stopped()`. Each run adds an in-memory execution history to its
machine's `execution_histories`.

From a state's script the controls act on that state's machine, as the debugger's do: `pause()` holds every
container at its next decision point until a `start()`; `stop()` preempts the machine (preemption handlers
run); `step_mode()` holds and waits for step commands; the step commands themselves and `join()` raise
`RuntimeError` there."""

import time

from rafcon_rs import _native
from rafcon.core.execution.execution_status import ExecutionStatus, StateMachineExecutionStatus
from rafcon.utils import log

logger = log.get_logger(__name__)

_S = StateMachineExecutionStatus


def _in_script():
    return _native.machine_mode() is not None


def _control(command):
    if not _native.control_machine(command):
        raise RuntimeError("state_machine_execution_engine.%s() needs a running state machine" % command)



def _existing_start(sm, path):
    """RAFCON compat: a start state path is followed as far as its states exist; from the first id that names no
    child on, states start from their own start states (RAFCON looks each container's children up in the
    path's prefixes). `None`: not even the root's child exists."""
    if sm is None:
        return path
    ids = path.split("/")
    for n in range(len(ids), 1, -1):
        if sm.get_state_by_path("/".join(ids[:n])) is not None:
            return "/".join(ids[:n])
    return None

class ExecutionEngine(object):
    _instance = None

    @classmethod
    def instance(cls, state_machine_manager=None):
        if cls._instance is None:
            cls._instance = cls(state_machine_manager)
        return cls._instance

    def __init__(self, state_machine_manager=None):
        self.state_machine_manager = state_machine_manager
        self._status = ExecutionStatus(engine=self)
        self._mode = _S.STOPPED
        self._execution = None
        self._running_sm = None
        self._history = None
        self._finished_seen = True
        self.start_state_paths = []
        self.run_to_states = []
        self.synchronization_counter = 0
        self.state_counter = 0
        self.new_execution_command_handled = True
        self.stop_state_machine_after_finishing_step = False
        self.running_only_selected_state = False
        from rafcon.core.execution.breakpoint_manager import BreakpointManager
        self.breakpoint_manager = BreakpointManager()

    # ------------------------------------------------------------------------------------------ state

    def _manager(self):
        if self.state_machine_manager is None:
            from rafcon.core.singleton import state_machine_manager
            self.state_machine_manager = state_machine_manager
        return self.state_machine_manager

    def _sync(self):
        """Takes in the end of the current run (RAFCON's engine does it on its own thread)."""
        e = self._execution
        if e is not None and not self._finished_seen and e.finished:
            e.join(5.0)
            self._finished_seen = True
            # the run keeps its own records (the machine's next run has others): read when first asked for
            self._history._run_ended()
            # RAFCON's engine sets FINISHED when the machine's thread ends, after a stop too
            self._mode = _S.FINISHED
            self.run_to_states = []
            self._manager()._active_state_machine_id = None

    def _current_mode(self):
        if _in_script():
            return _S[_native.machine_mode()]
        self._sync()
        e = self._execution
        if e is not None and not self._finished_seen:
            try:
                return _S[e.mode]
            except KeyError:
                return self._mode
        return self._mode

    @property
    def status(self):
        return self._status

    def finished_or_stopped(self):
        mode = self._current_mode()
        return mode is _S.STOPPED or mode is _S.FINISHED

    @property
    def state_machine_running(self):
        self._sync()
        return self._execution is not None and not self._finished_seen

    # ------------------------------------------------------------------------------------------ runs

    def _begin(self, mode, path=None, start_from=None, state_machine_id=None):
        manager = self._manager()
        if state_machine_id is not None:
            manager.active_state_machine_id = state_machine_id
        sm = manager.get_active_state_machine()
        if sm is None:
            logger.error("There exists no active state machine!")
            return
        from rafcon.core.config import global_config
        doc = sm._doc()
        history = sm._add_new_execution_history()
        self._execution = _native.start(
            doc, [], mode, path, start_from or None, False,
            bool(global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE", True)),
            bool(global_config.get_config_value("SCRIPT_RECOMPILATION_ON_STATE_EXECUTION", True)))
        history._attach(self._execution, sm)
        self._history = history
        self._running_sm = sm
        self._finished_seen = False
        self._mode = _S.STARTED

    def start(self, state_machine_id=None, start_state_path=None):
        """Starts the active machine (or the one with `state_machine_id`) from its start (or the state at
        `start_state_path`); resumes it if it runs."""
        if _in_script():
            if start_state_path is not None:
                raise RuntimeError("state_machine_execution_engine.start(start_state_path=...) is not available "
                                   "to scripts in rafcon-rs")
            _control("start")
            return
        if not self.finished_or_stopped():
            self.run_to_states = []
            self._execution.resume()
            self._mode = _S.STARTED
            return
        if self.state_machine_running:
            logger.warning("An old state machine is still running! Make sure that it terminates, before you can "
                           "start another state machine! {0}".format(self))
            return
        if start_state_path:
            sm = self._manager().get_state_machine(state_machine_id) if state_machine_id is not None \
                else self._manager().get_active_state_machine()
            start_state_path = _existing_start(sm, start_state_path)
        self._begin("run", start_from=start_state_path, state_machine_id=state_machine_id)

    def stop(self):
        if _in_script():
            _control("stop")
            return
        if self._execution is not None and not self._finished_seen:
            self._execution.stop()
        self._mode = _S.STOPPED
        self.run_to_states = []

    def pause(self):
        if _in_script():
            _control("pause")
            return
        if self._manager().active_state_machine_id is None or self._execution is None or self.finished_or_stopped():
            logger.info("'Pause' is not a valid action to initiate state machine execution.")
            return
        self._execution.pause()
        self._mode = _S.PAUSED

    def join(self, timeout=None):
        """Waits until the run has ended (at most `timeout` seconds): whether it has."""
        if _in_script():
            raise RuntimeError("state_machine_execution_engine.join() from a script would wait for its own end")
        if self._execution is None:
            logger.warning("Cannot join as state machine was not started yet.")
            return False
        finished = self._execution.join(timeout if timeout else None) is not None
        self._sync()
        return finished

    def _step(self, what):
        if _in_script():
            raise RuntimeError("state_machine_execution_engine.%s() is not available to scripts in rafcon-rs: use "
                               "`rafcon debug` or the GUI to step" % what)
        self.run_to_states = []
        if self.finished_or_stopped():
            self._begin("step")
            self._mode = _S.STEP_MODE
            return
        self._command(what)

    def _command(self, what, *args):
        """Gives the run a step command. RAFCON's engine keeps a command until execution gets to its next
        decision point: a run that does not hold yet (it just started, or a state still runs) is waited for."""
        if not self._execution.holds() and self._current_mode() not in (_S.STARTED, _S.PAUSED):
            if not self._execution.wait_for_hold(None):
                return
        getattr(self._execution, what)(*args)

    def step_mode(self, state_machine_id=None):
        if _in_script():
            _control("step_mode")
            return
        if state_machine_id is not None and self.finished_or_stopped():
            self._manager().active_state_machine_id = state_machine_id
        self.run_to_states = []
        if self.finished_or_stopped():
            self._begin("step")
        else:
            self._execution.step_mode()
        self._mode = _S.STEP_MODE

    def step_into(self):
        self._step("step_into")

    def step_over(self):
        self._step("step_over")

    def step_out(self):
        self._step("step_out")

    def backward_step(self):
        if _in_script():
            raise RuntimeError("state_machine_execution_engine.backward_step() is not available to scripts")
        from rafcon.core.config import global_config
        if not global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE", True):
            logger.error("Backward stepping is not allowed if the execution histories are disabled")
            return
        if self._execution is not None and not self.finished_or_stopped():
            self._command("step_back")

    def run_to_selected_state(self, path, state_machine_id=None):
        """Runs until right before the state at `path` (state ids from the root, joined by `/`)."""
        if _in_script():
            raise RuntimeError("state_machine_execution_engine.run_to_selected_state() is not available to "
                               "scripts in rafcon-rs")
        self.run_to_states = [path]
        if not self.finished_or_stopped():
            self._execution.run_to(path)
        else:
            self._begin("run_to", path=path, state_machine_id=state_machine_id)
        self._mode = _S.RUN_TO_SELECTED_STATE

    def run_selected_state(self, start_state_path=None, state_machine_id=None):
        """Runs the state at `start_state_path` (the whole concurrency state if it is inside one), then holds."""
        if not self.finished_or_stopped():
            self.stop()
            self.join(10)
        self._begin("run_selected", path=start_state_path, state_machine_id=state_machine_id)
        self._mode = _S.RUN_SELECTED_STATE

    def run_only_selected_state(self, start_state_path=None, state_machine_id=None):
        """Runs only the state at `start_state_path`, then stops."""
        if not self.finished_or_stopped():
            self.stop()
            self.join(10)
        self._begin("run_only", path=start_state_path, state_machine_id=state_machine_id)
        self._mode = _S.RUN_ONLY_SELECTED_STATE

    def set_start_path(self, state_path):
        self.start_state_paths = []
        if state_path:
            cur = ""
            for p in state_path.split("/"):
                cur = p if cur == "" else cur + "/" + p
                self.start_state_paths.append(cur)

    def execute_state_machine_from_path(self, state_machine=None, path=None, start_state_path=None,
                                        wait_for_execution_finished=True):
        """Loads the machine in `path` (unless `state_machine` is given), runs it and, by default, waits for its
        end; returns the machine."""
        import rafcon.core.singleton
        if not state_machine:
            if not path:
                raise ValueError("You must provide either a state machine or a path to a state machine for execution")
            from rafcon.core.storage import storage
            state_machine = storage.load_state_machine_from_path(path)
            rafcon.core.singleton.state_machine_manager.add_state_machine(state_machine)
        self.start(state_machine.state_machine_id, start_state_path=start_state_path)
        if wait_for_execution_finished:
            self.join()
            self.stop()
        return state_machine

    def set_execution_mode(self, execution_mode, notify=True):
        if not isinstance(execution_mode, StateMachineExecutionStatus):
            raise TypeError("status must be of type StateMachineExecutionStatus")
        if execution_mode is _S.STOPPED:
            self.stop()
        elif execution_mode is _S.PAUSED:
            self.pause()
        elif execution_mode is _S.STARTED:
            self.start()
        else:
            self._mode = execution_mode

    def recompile_execution_scripts_recursively(self):
        """Scripts are compiled when a run starts."""

    def _wait_for_holding(self, timeout=None):
        """Waits until execution holds (after a step or at a breakpoint) or the run ends: whether it holds."""
        if self._execution is None:
            return False
        return self._execution.wait_for_hold(timeout)
