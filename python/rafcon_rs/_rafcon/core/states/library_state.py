"""`rafcon.core.states.library_state`: `LibraryState`. A library state a script makes
(`LibraryState("generic", "wait")`) gets its content from the machine's library paths when it is added to a
container."""

from rafcon.core.states.state import State


class LibraryState(State):
    __slots__ = ()
    _kind = "LibraryState"

    def __init__(self, library_path=None, library_name=None, version=None, name=None, state_id=None,
                 income=None, outcomes=None, input_data_port_runtime_values=None,
                 use_runtime_value_input_data_ports=None, output_data_port_runtime_values=None,
                 use_runtime_value_output_data_ports=None, allow_user_interaction=True, safe_init=True,
                 skip_runtime_data_initialization=False, state_name=None):
        name = name if name is not None else state_name
        State.__init__(self, name if name is not None else library_name, state_id)
        self._set_library(library_path, library_name, version)

    @property
    def library_path(self):
        return self._library()[0]

    @property
    def library_name(self):
        return self._library()[1]

    @property
    def version(self):
        return self._library()[2]

    @property
    def state_copy(self):
        """The library's root state, as it runs inside this library state."""
        return self._state_copy()

    @property
    def input_data_port_runtime_values(self):
        return self._runtime_values()[0]

    @property
    def use_runtime_value_input_data_ports(self):
        return self._runtime_values()[1]

    @property
    def output_data_port_runtime_values(self):
        return self._runtime_values()[2]

    @property
    def use_runtime_value_output_data_ports(self):
        return self._runtime_values()[3]
