"""`rafcon.core.states.execution_state`: `ExecutionState`, the class of `self` in a script."""

from rafcon.core.states.state import State


class ExecutionState(State):
    __slots__ = ()
    _kind = "ExecutionState"

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, path=None, filename=None, check_path=True, safe_init=True):
        State.__init__(self, name, state_id, input_data_ports, output_data_ports, income, outcomes)

    @property
    def script_text(self):
        return self._get_script_text()

    @script_text.setter
    def script_text(self, text):
        self._set_script_text(text)
