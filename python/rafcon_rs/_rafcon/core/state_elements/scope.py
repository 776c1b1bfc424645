"""`rafcon.core.state_elements.scope`: `ScopedVariable` (a container's variable) and `ScopedData` (one
entry of a container's scoped data)."""

from rafcon.core.state_elements.data_port import DataPort
from rafcon.core.state_elements.state_element import StateElement


class ScopedVariable(DataPort):
    def __init__(self, name=None, data_type=None, default_value=None, scoped_variable_id=None, parent=None,
                 safe_init=True):
        DataPort.__init__(self, name, data_type, default_value, scoped_variable_id, parent, safe_init=safe_init)

    def __str__(self):
        return "ScopedVariable '{0}' [{1}] ({3} {2})".format(self.name, self.data_port_id, self.data_type,
                                                             self.default_value)


class ScopedData(StateElement):
    def __init__(self, name=None, value=None, value_type=None, from_state=None, data_port_type=None, parent=None,
                 safe_init=True):
        StateElement.__init__(self, parent)
        self._name = name
        self._value = value
        self._value_type = value_type if value_type is not None else type(value)
        self._from_state = from_state
        self._data_port_type = data_port_type

    name = property(lambda self: self._name)
    value = property(lambda self: self._value)
    value_type = property(lambda self: self._value_type)
    from_state = property(lambda self: self._from_state)
    data_port_type = property(lambda self: self._data_port_type)

    @property
    def state_element_id(self):
        return self._name

    def __str__(self):
        return "ScopedData: \n name: %s \n data_type: %s \n value: %s \n from_state %s" % (
            self.name, self.value_type, self.value, self.from_state)
