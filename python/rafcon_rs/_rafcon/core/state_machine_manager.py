"""`rafcon.core.state_machine_manager`: `StateMachineManager`, the machines of the process by id and the
active one (the one the execution engine runs). In a running script, `get_active_state_machine()` is the
script's machine."""

from rafcon_rs import _native
from rafcon.utils import log

logger = log.get_logger(__name__)


class StateMachineManager(object):
    _instance = None

    @classmethod
    def instance(cls, state_machines=None):
        if cls._instance is None:
            cls._instance = cls(state_machines)
        return cls._instance

    def __init__(self, state_machines=None):
        self._state_machines = {}
        self._active_state_machine_id = None
        for sm in state_machines or []:
            self.add_state_machine(sm)

    def delete_all_state_machines(self):
        """Removes every machine but the active one (RAFCON's rule)."""
        for sm_id in list(self._state_machines):
            if sm_id != self._active_state_machine_id:
                self.remove_state_machine(sm_id)

    def add_state_machine(self, state_machine):
        """Registers a machine and returns its id. RAFCON compat: its docstring says the first machine becomes
        the active one, its code leaves the active machine unset (`engine.start(sm_id)` sets it)."""
        from rafcon.core.state_machine import StateMachine
        if not isinstance(state_machine, StateMachine):
            raise AttributeError("State machine must be of type StateMachine")
        if state_machine.file_system_path is not None:
            if self.is_state_machine_open(state_machine.file_system_path):
                raise AttributeError("The state machine is already open {0}".format(state_machine.file_system_path))
        self._state_machines[state_machine.state_machine_id] = state_machine
        return state_machine.state_machine_id

    def remove_state_machine(self, state_machine_id):
        from rafcon.core.singleton import state_machine_execution_engine as engine
        if state_machine_id in self._state_machines:
            if self._active_state_machine_id == state_machine_id and not engine.finished_or_stopped():
                engine.stop()
                engine.join()
            sm = self._state_machines.pop(state_machine_id)
            sm.destroy_execution_histories()
            return sm
        logger.error("There is no state_machine with state_machine_id: %s" % state_machine_id)
        return None

    def remove_state_machine_by_path(self, state_machine_path):
        sm = self.get_open_state_machine_of_file_system_path(state_machine_path)
        if sm is not None:
            self.remove_state_machine(sm.state_machine_id)

    def get_active_state_machine(self):
        running = _native.current_machine()
        if running is not None:
            return running
        return self._state_machines.get(self._active_state_machine_id)

    def get_state_machine(self, state_machine_id):
        return self._state_machines.get(state_machine_id)

    def get_sm_id_for_root_state_id(self, root_state_id):
        for sm_id, sm in self._state_machines.items():
            if sm.root_state is not None and sm.root_state.state_id == root_state_id:
                return sm_id
        return None

    def get_open_state_machine_of_file_system_path(self, file_system_path):
        import os
        for sm in self._state_machines.values():
            if sm.file_system_path is not None and \
                    os.path.realpath(sm.file_system_path) == os.path.realpath(file_system_path):
                return sm
        return None

    def is_state_machine_open(self, file_system_path):
        return self.get_open_state_machine_of_file_system_path(file_system_path) is not None

    def has_dirty_state_machine(self):
        return any(sm.marked_dirty for sm in self._state_machines.values())

    def open_state_machines(self, state_machine_path_by_sm_id):
        from rafcon.core.storage import storage
        for sm_id, path in state_machine_path_by_sm_id.items():
            self.add_state_machine(storage.load_state_machine_from_path(path, sm_id))

    @property
    def state_machines(self):
        running = _native.current_machine()
        if running is not None and not self._state_machines:
            return {running.state_machine_id: running}
        return self._state_machines

    @property
    def active_state_machine_id(self):
        running = _native.current_machine()
        if running is not None and self._active_state_machine_id is None:
            return running.state_machine_id
        return self._active_state_machine_id

    @active_state_machine_id.setter
    def active_state_machine_id(self, state_machine_id):
        from rafcon.core.singleton import state_machine_execution_engine as engine
        if state_machine_id is not None:
            if state_machine_id not in self._state_machines:
                raise AttributeError("State machine not in list of all state machines")
        if not engine.finished_or_stopped() and state_machine_id != self._active_state_machine_id:
            raise AttributeError("Active state machine can not be changed because state machine execution is active.")
        self._active_state_machine_id = state_machine_id
