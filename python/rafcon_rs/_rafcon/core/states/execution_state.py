"""`rafcon.core.states.execution_state`: `ExecutionState`, the class of `self` in a script."""

from rafcon.core.script import DEFAULT_SCRIPT, Script
from rafcon.core.states.state import State


class ExecutionState(State):
    __slots__ = ()
    _kind = "ExecutionState"

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, path=None, filename=None, check_path=True, safe_init=True):
        self._make(type(self)._kind, name, state_id, DEFAULT_SCRIPT)
        self._take_elements(input_data_ports, output_data_ports, outcomes)

    def __eq__(self, other):
        if not isinstance(other, self.__class__):
            return False
        return str(self) == str(other) and self.script_text == other.script_text

    __hash__ = State.__hash__

    @property
    def name(self):
        return State.name.fget(self)

    @name.setter
    def name(self, name):
        if name is None:
            # RAFCON compat: its setter takes None, then making the state's logger of that name fails with
            # this AttributeError; rafcon-rs keeps the old name (a state's name is a string).
            raise AttributeError("'NoneType' object has no attribute 'startswith'")
        State.name.fset(self, name)

    @property
    def script_text(self):
        return self._get_script_text()

    @script_text.setter
    def script_text(self, text):
        if not isinstance(text, str):
            raise ValueError("The script text needs to be a string")
        self._set_script_text(text)

    @property
    def script(self):
        return Script(parent=self)

    @script.setter
    def script(self, script):
        self.script_text = script.script if isinstance(script, Script) else script
