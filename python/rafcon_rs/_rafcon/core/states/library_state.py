"""`rafcon.core.states.library_state`: `LibraryState`. Made with `LibraryState(library_path, library_name)`,
its content is read at once from the library roots (RAFCON's library manager; in a script, the running
machine's): its outcomes and ports are the library's, its runtime values start at the library's defaults.
A library that cannot be found raises `LibraryNotFoundException`."""

from rafcon.core.custom_exceptions import LibraryNotFoundException
from rafcon.core.states.state import State
from rafcon.utils import type_helpers


class LibraryState(State):
    __slots__ = ()
    _kind = "LibraryState"

    def __init__(self, library_path=None, library_name=None, version=None, name=None, state_id=None,
                 income=None, outcomes=None, input_data_port_runtime_values=None,
                 use_runtime_value_input_data_ports=None, output_data_port_runtime_values=None,
                 use_runtime_value_output_data_ports=None, allow_user_interaction=True, safe_init=True,
                 skip_runtime_data_initialization=False, state_name=None):
        if name is None:
            name = state_name
        # The default name counts as in RAFCON, though the library's name replaces it.
        self._make("ExecutionState", name, state_id, None)
        try:
            # RAFCON compat: the state keeps str(version) of its constructor ("None" if none), not the library's
            lib_version = self._set_library(library_path, library_name, str(version), name)
        except LookupError as e:
            raise LibraryNotFoundException(str(e))
        if str(lib_version) != str(version) and str(lib_version) != "None":
            raise AttributeError("Library does not have the correct version!")
        from rafcon.core.singleton import library_manager
        library_manager._loaded(self.lib_os_path)
        if name is None:
            # RAFCON: the default name is counted, then the library's root state's name replaces it
            self.name = self.state_copy.name
        for values, flags, kind in ((input_data_port_runtime_values, use_runtime_value_input_data_ports, "input"),
                                    (output_data_port_runtime_values, use_runtime_value_output_data_ports, "output")):
            ports = self.input_data_ports if kind == "input" else self.output_data_ports
            for port_id, value in (values or {}).items():
                if port_id not in ports:
                    continue
                if isinstance(value, str):
                    try:
                        value = type_helpers.convert_string_value_to_type_value(value, ports[port_id].data_type)
                    except AttributeError:
                        value = ports[port_id].default_value
                use = (flags or {}).get(port_id, True)
                self._set_runtime_value(kind, port_id, value, use)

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
    def lib_os_path(self):
        from rafcon_rs import _native
        try:
            return _native.library_folder(self.library_path, self.library_name)
        except LookupError:
            return None

    @property
    def state_copy(self):
        """The library's root state, as it runs inside this library state."""
        return self._state_copy()

    @property
    def input_data_port_runtime_values(self):
        return _RuntimeValues(self, "input", False, self._runtime_values()[0])

    @property
    def use_runtime_value_input_data_ports(self):
        return _RuntimeValues(self, "input", True, self._runtime_values()[1])

    @property
    def output_data_port_runtime_values(self):
        return _RuntimeValues(self, "output", False, self._runtime_values()[2])

    @property
    def use_runtime_value_output_data_ports(self):
        return _RuntimeValues(self, "output", True, self._runtime_values()[3])

    def _runtime(self, kind, data_port_id, value=None, use=None):
        values, flags = (self._runtime_values()[0:2] if kind == "input" else self._runtime_values()[2:4])
        ports = self.input_data_ports if kind == "input" else self.output_data_ports
        if data_port_id not in ports:
            # RAFCON looks the port up in a dict: KeyError
            raise KeyError("{0} data port with id {1} does not exist in library state {2}".format(
                kind, data_port_id, self.name))
        if value is None and use is None:
            return
        if value is None:
            value = values.get(data_port_id)
        elif isinstance(value, str):
            value = type_helpers.convert_string_value_to_type_value(value, ports[data_port_id].data_type)
        if use is None:
            use = flags.get(data_port_id, True)
        self._set_runtime_value(kind, data_port_id, value, bool(use))

    def set_input_runtime_value(self, input_data_port_id, value):
        self._runtime("input", input_data_port_id, value=value)

    def set_use_input_runtime_value(self, input_data_port_id, use_value):
        self._runtime("input", input_data_port_id, use=use_value)

    def set_output_runtime_value(self, output_data_port_id, value):
        self._runtime("output", output_data_port_id, value=value)

    def set_use_output_runtime_value(self, output_data_port_id, use_value):
        self._runtime("output", output_data_port_id, use=use_value)

    def add_outcome(self, name, outcome_id=None):
        raise NotImplementedError("Add outcome is not implemented for library state {}".format(self))

    def remove_outcome(self, outcome_id, force=False, destroy=True):
        raise NotImplementedError("Remove outcome is not implemented for library state {}".format(self))

    def add_input_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
        raise NotImplementedError("Add input data port is not implemented for library state {}".format(self))

    def add_output_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
        raise NotImplementedError("Add output data port is not implemented for library state {}".format(self))

    def remove_input_data_port(self, data_port_id, force=False, destroy=True):
        raise NotImplementedError("Remove input data port is not implemented for library state {}".format(self))

    def remove_output_data_port(self, data_port_id, force=False, destroy=True):
        raise NotImplementedError("Remove output data port is not implemented for library state {}".format(self))

    def get_states_statistics(self, hierarchy_level):
        copy = self.state_copy
        return copy.get_states_statistics(hierarchy_level) if copy is not None else (1, hierarchy_level + 1)


class _RuntimeValues(dict):
    """A library state's runtime values (or their use flags) by port id. RAFCON hands out its own dicts, so
    a program may write into them (`state.input_data_port_runtime_values[port_id] = 5`): a write here goes
    to the state."""

    def __init__(self, state, kind, flags, values):
        dict.__init__(self, values)
        self._state, self._kind, self._flags = state, kind, flags

    def __setitem__(self, port_id, value):
        if self._flags:
            self._state._runtime(self._kind, port_id, use=bool(value))
        else:
            self._state._runtime(self._kind, port_id, value=value)
        dict.__setitem__(self, port_id, value)
