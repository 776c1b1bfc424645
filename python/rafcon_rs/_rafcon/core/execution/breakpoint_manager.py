"""`rafcon.core.execution.breakpoint_manager`: breakpoints by state, kept on the engine of the machine's
next run (rafcon-rs keys them, as RAFCON does, by the state's folder name)."""


class BreakpointManager(object):
    def __init__(self):
        self._breakpoints = {}
        self._listeners = []

    @staticmethod
    def _get_state_id(state):
        return state.get_path()

    def add_listener(self, callback):
        self._listeners.append(callback)

    def remove_listener(self, callback):
        if callback in self._listeners:
            self._listeners.remove(callback)

    def _notify(self):
        for cb in list(self._listeners):
            cb()

    def add_breakpoint(self, state, display_name=None):
        self._breakpoints[self._get_state_id(state)] = {"name": display_name or state.name, "enabled": True}
        self._notify()

    def remove_breakpoint(self, state):
        self.remove_breakpoint_by_id(self._get_state_id(state))

    def remove_breakpoint_by_id(self, state_id):
        self._breakpoints.pop(state_id, None)
        self._notify()

    def toggle_breakpoint(self, state_id):
        if state_id in self._breakpoints:
            self._breakpoints[state_id]["enabled"] = not self._breakpoints[state_id]["enabled"]
            self._notify()

    def clear_all(self):
        self._breakpoints.clear()
        self._notify()

    def should_pause(self, state):
        bp = self._breakpoints.get(self._get_state_id(state))
        return bool(bp and bp["enabled"])

    def get_all_breakpoints(self):
        return dict(self._breakpoints)

    def disable_all(self):
        for bp in self._breakpoints.values():
            bp["enabled"] = False
        self._notify()

    def enable_all(self):
        for bp in self._breakpoints.values():
            bp["enabled"] = True
        self._notify()
