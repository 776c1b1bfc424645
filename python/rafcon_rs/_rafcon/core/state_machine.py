"""`rafcon.core.state_machine`: `StateMachine`, the parent of a root state (`self.parent` of the root,
`self.get_state_machine()`)."""

import itertools

_ids = itertools.count(1)


class StateMachine(object):
    def __init__(self, root_state=None, version=None, creation_time=None, state_machine_id=None):
        self.state_machine_id = state_machine_id if state_machine_id is not None else next(_ids)
        self._root_state = root_state
        self.version = version
        self.creation_time = creation_time
        self.file_system_path = None

    @classmethod
    def _running(cls, root_state, file_system_path, state_machine_id):
        """The machine a running script belongs to (made by rafcon-rs)."""
        sm = cls.__new__(cls)
        sm.state_machine_id = state_machine_id
        sm._root_state = root_state
        sm.version = None
        sm.creation_time = None
        sm.file_system_path = file_system_path
        return sm

    @property
    def root_state(self):
        return self._root_state

    def get_state_by_path(self, path, as_check=False):
        """The state at `path` (state ids joined by `/`, the root's first), or None."""
        ids = path.split("/")
        state = self._root_state
        if state is None or state.state_id != ids[0]:
            return None
        for sid in ids[1:]:
            copy = getattr(state, "state_copy", None)
            if copy is not None and copy.state_id == sid:
                state = copy
                continue
            children = getattr(state, "states", None)
            if children is None or sid not in children:
                return None
            state = children[sid]
        return state

    def __str__(self):
        return "StateMachine %s: %s" % (self.state_machine_id, self._root_state)
