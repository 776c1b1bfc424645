"""`rafcon.core.state_elements.data_port`: `InputDataPort` and `OutputDataPort` (`data_port_id`, `name`,
`data_type` — a Python type where Python knows the name —, `default_value`). RAFCON's checks: a string
default is converted to the type (`AttributeError` if it cannot be), another value must be of the type
(`TypeError`), an unknown type name is a `ValueError`."""

from rafcon.core.state_elements.state_element import StateElement
from rafcon.utils import type_helpers

_PORT_KIND = {"InputDataPort": "input", "OutputDataPort": "output", "ScopedVariable": "scoped"}


def _type_of(data_type):
    """A port type as a Python type, or its name if Python cannot import it (a loaded machine's)."""
    if data_type is None:
        return type(None)
    if isinstance(data_type, str):
        try:
            return type_helpers.convert_string_to_type(data_type)
        except ValueError:
            return data_type
    return data_type


def check_default_value(default_value, data_type, port=None):
    """RAFCON's check of a default for `data_type`: strings converted, other values of the type."""
    if default_value is None:
        return None
    if isinstance(default_value, str):
        if default_value == "None":
            return None
        if isinstance(data_type, type) or data_type is None:
            converted = type_helpers.convert_string_value_to_type_value(default_value, data_type or type(None))
            if converted is None:
                raise AttributeError("Could not convert default value '{0}' to data type '{1}'.".format(
                    default_value, data_type))
            return converted
        return default_value
    if isinstance(data_type, type) and not isinstance(default_value, data_type):
        where = ""
        if port is not None and port.parent is not None:
            where = port.parent.get_path()
        raise TypeError("Handed default value '{0}' is of type '{1}' but data port data type is {2}{3} of {4}.".format(
            default_value, type(default_value), data_type, port if port is not None else "", where))
    return default_value


class DataPort(StateElement):
    def __init__(self, name=None, data_type=None, default_value=None, data_port_id=None, parent=None,
                 force_type=False, init_without_default_value_type_exceptions=False, safe_init=True):
        if type(self) is DataPort and not force_type:
            raise NotImplementedError
        StateElement.__init__(self, None, safe_init)
        self._data_port_id = 0 if data_port_id is None else data_port_id
        self._name = None
        self._data_type = type(None)
        self._default_value = None
        if safe_init:
            self.name = name
        else:
            self._name = name
        if data_type is not None:
            if safe_init:
                try:
                    self._data_type = type_helpers.convert_string_to_type(data_type)
                except ValueError as e:
                    raise ValueError("Could not change data type to '{0}': {1}".format(data_type, e))
            else:
                self._data_type = _type_of(data_type)
        if safe_init and not init_without_default_value_type_exceptions:
            self._default_value = check_default_value(default_value, self._data_type, self)
        else:
            self._default_value = default_value
        self._set_parent(parent)

    @classmethod
    def _of(cls, parent, data_port_id, name, data_type, default_value):
        p = cls._make(parent)
        p._data_port_id = data_port_id
        p._name = name
        p._data_type = _type_of(data_type)
        p._default_value = default_value
        return p

    def _kind(self):
        return _PORT_KIND.get(type(self).__name__, "input")

    @property
    def data_port_id(self):
        return self._data_port_id

    @property
    def state_element_id(self):
        return self._data_port_id

    @property
    def name(self):
        return self._name

    @name.setter
    def name(self, name):
        if not isinstance(name, str):
            raise TypeError("Name must be a string")
        if len(name) < 1:
            raise ValueError("Name cannot be empty")
        owner = self._owner()
        if owner is not None:
            owner._rename_port(self._kind(), self._data_port_id, name)
        self._name = name

    @property
    def data_type(self):
        return self._data_type

    @data_type.setter
    def data_type(self, data_type):
        try:
            new = type_helpers.convert_string_to_type(data_type)
        except ValueError as e:
            raise ValueError("Could not change data type to '{0}': {1}".format(data_type, e))
        owner = self._owner()
        if owner is not None:
            # RAFCON: only the type changes; a default that no longer fits is kept
            owner._set_port_type(self._kind(), self._data_port_id, new, None, True)
        self._data_type = new

    def change_data_type(self, data_type, default_value=None):
        """Changes type and default together (a default that no longer fits becomes None, int and float are
        converted), as RAFCON does."""
        try:
            new = type_helpers.convert_string_to_type(data_type)
        except ValueError as e:
            raise ValueError("Could not change data type to '{0}': {1}".format(data_type, e))
        owner = self._owner()
        if owner is not None:
            owner._set_port_type(self._kind(), self._data_port_id, new, default_value)
            self._default_value = owner._port(self._kind(), self._data_port_id).default_value
        else:
            self._default_value = default_value if default_value is not None else self._default_value
        self._data_type = new

    @property
    def default_value(self):
        return self._default_value

    @default_value.setter
    def default_value(self, default_value):
        value = self.check_default_value(default_value)
        owner = self._owner()
        if owner is not None:
            owner._set_port_default(self._kind(), self._data_port_id, value)
        self._default_value = value

    def check_default_value(self, default_value, data_type=None):
        return check_default_value(default_value, self._data_type if data_type is None else data_type, self)

    def to_dict(self):
        return {"data_port_id": self._data_port_id, "name": self._name, "data_type": self._data_type,
                "default_value": self._default_value}

    def __str__(self):
        return "DataPort '{0}' [{1}] ({3} {2})".format(self.name, self.data_port_id, self.data_type,
                                                       self.default_value)

    def __copy__(self):
        return self.__class__._of(None, self._data_port_id, self._name, self._data_type, self._default_value)

    def __deepcopy__(self, memo=None):
        import copy
        return self.__class__._of(None, self._data_port_id, self._name, self._data_type,
                                  copy.deepcopy(self._default_value))


class InputDataPort(DataPort):
    pass


class OutputDataPort(DataPort):
    pass
