"""`rafcon.core.state_machine`: `StateMachine`, a root state with its header (version, creation time), its
id among the machines of the process, and the execution histories of its runs. `self.parent` of a running
root state is one too."""

import time

from rafcon_rs import _native
from rafcon.core.id_generator import generate_state_machine_id


def _now():
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime())


class StateMachine(object):
    def __init__(self, root_state=None, version=None, creation_time=None, state_machine_id=None):
        self.state_machine_id = generate_state_machine_id() if state_machine_id is None else state_machine_id
        self._root_state = None
        self.version = version
        self.creation_time = creation_time if creation_time else _now()
        self._execution_histories = []
        self._file_system_path = None
        self._marked_dirty = True
        self.supports_saving_state_names = True
        if root_state:
            self.root_state = root_state

    @classmethod
    def _running(cls, root_state, file_system_path, state_machine_id):
        """The machine a running script belongs to (made by rafcon-rs)."""
        sm = cls.__new__(cls)
        sm.state_machine_id = state_machine_id
        sm._root_state = root_state
        sm.version = None
        sm.creation_time = None
        sm._execution_histories = []
        sm._file_system_path = file_system_path
        sm._marked_dirty = False
        sm.supports_saving_state_names = True
        return sm

    @classmethod
    def _of_doc(cls, doc, state_machine_id=None):
        """The machine held in `doc` (a loaded one)."""
        version, creation_time, _, _ = _native.doc_header(doc)
        sm = cls(None, version, creation_time, state_machine_id)
        sm.root_state = _native.root_object(doc)
        sm._file_system_path = _native.doc_status(doc)[3]
        sm._marked_dirty = False
        return sm

    @property
    def root_state(self):
        return self._root_state

    @root_state.setter
    def root_state(self, root_state):
        from rafcon.core.states.state import State
        if not isinstance(root_state, State):
            raise AttributeError("root_state has to be of type State")
        doc = root_state._doc()
        if doc is None or root_state._model_path() != root_state.state_id:
            raise AttributeError("the root state of a state machine must be a state of no other container")
        if self._root_state is not None and self._root_state is not root_state:
            old = self._root_state._doc()
            if old is not None:
                _native.set_machine(old, None)
        _native.set_machine(doc, self)
        self._root_state = root_state

    def _doc(self):
        return None if self._root_state is None else self._root_state._doc()

    @property
    def execution_histories(self):
        """The in-memory execution history of each run, oldest first."""
        return self._execution_histories

    def clear_execution_histories(self):
        del self._execution_histories[:]

    def join(self):
        """Waits for the end of this machine's run (RAFCON joins the root state's thread)."""
        from rafcon.core.singleton import state_machine_execution_engine as engine
        if engine._running_sm is self and engine._execution is not None:
            engine._execution.join(None)

    def destroy_execution_histories(self):
        self.clear_execution_histories()

    def _add_new_execution_history(self):
        from rafcon.core.execution.in_memory_execution_history import InMemoryExecutionHistory
        history = InMemoryExecutionHistory(root_state_name=self.root_state.name)
        self._execution_histories.append(history)
        return history

    @property
    def marked_dirty(self):
        # RAFCON compat: the core only keeps the flag (True when made, False after loading or saving); RAFCON's
        # GUI sets it on edits
        return self._marked_dirty

    @marked_dirty.setter
    def marked_dirty(self, marked_dirty):
        if not isinstance(marked_dirty, bool):
            raise AttributeError("marked_dirty has to be of type bool")
        self._marked_dirty = marked_dirty

    @property
    def file_system_path(self):
        return self._file_system_path

    @file_system_path.setter
    def file_system_path(self, file_system_path):
        if not isinstance(file_system_path, str):
            raise AttributeError("file_system_path has to be a string")
        self._file_system_path = file_system_path

    def get_state_by_path(self, path, as_check=False):
        """The state at `path` (state ids joined by `/`, the root's first), or None."""
        if not path:
            return None
        from rafcon.core.states.container_state import ContainerState
        ids = path.split("/")
        state = self._root_state
        if state is None or state.state_id != ids[0]:
            return None
        for sid in ids[1:]:
            copy = getattr(state, "state_copy", None)
            if copy is not None:
                if copy.state_id != sid:
                    return None
                state = copy
                continue
            if not isinstance(state, ContainerState):
                return None
            state = state._state(sid)
            if state is None:
                return None
        return state

    def change_root_state_type(self, new_state_class):
        raise NotImplementedError("change_root_state_type: change the type of a child with its container's "
                                  "change_state_type")

    def get_last_execution_log_filename(self):
        return None

    @staticmethod
    def state_machine_to_dict(state_machine):
        import rafcon
        return {"state_machine_version": state_machine.version, "used_rafcon_version": rafcon.__version__,
                "creation_time": state_machine.creation_time}

    def to_dict(self):
        return self.state_machine_to_dict(self)

    def acquire_modification_lock(self, blocking=True):
        return True

    def release_modification_lock(self):
        pass

    def __copy__(self):
        raise NotImplementedError("copying a state machine: load it again, or save it and load the copy")

    def __str__(self):
        return "StateMachine %s: %s" % (self.state_machine_id, self._root_state)


# rafcon-rs's own API (validate, save, run, start, undo, ...) on the same class (docs/python.md).
from rafcon_rs._api import install_machine_methods  # noqa: E402

install_machine_methods(StateMachine)
