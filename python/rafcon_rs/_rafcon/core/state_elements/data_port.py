"""`rafcon.core.state_elements.data_port`: `InputDataPort` and `OutputDataPort` (`data_port_id`, `name`,
`data_type` — a Python type where Python knows the name —, `default_value`)."""

from rafcon_rs import _native
from rafcon.core.state_elements.state_element import StateElement


def _type_of(data_type):
    if data_type is None:
        return object
    if isinstance(data_type, str):
        found = _native.python_type(data_type)
        return found if found is not None else data_type
    return data_type


class DataPort(StateElement):
    def __init__(self, name=None, data_type=None, default_value=None, data_port_id=None, parent=None,
                 force_type=False, init_without_default_value_type_exceptions=False, safe_init=True):
        StateElement.__init__(self, parent)
        self._name = name
        self._data_type = _type_of(data_type)
        self._default_value = default_value
        self._data_port_id = data_port_id

    @property
    def data_port_id(self):
        return self._data_port_id

    @property
    def state_element_id(self):
        return self._data_port_id

    @property
    def name(self):
        return self._name

    @property
    def data_type(self):
        return self._data_type

    @property
    def default_value(self):
        return self._default_value

    def __str__(self):
        return "DataPort '{0}' [{1}] ({3} {2})".format(self.name, self.data_port_id, self.data_type,
                                                       self.default_value)

    def __copy__(self):
        return self.__class__(self._name, self._data_type, self._default_value, self._data_port_id)

    def __deepcopy__(self, memo=None):
        return self.__copy__()


class InputDataPort(DataPort):
    pass


class OutputDataPort(DataPort):
    pass
