"""`rafcon.core.state_elements.data_flow`: `DataFlow`."""

from rafcon.core.state_elements.state_element import StateElement


class DataFlow(StateElement):
    def __init__(self, from_state=None, from_key=None, to_state=None, to_key=None, data_flow_id=None, parent=None,
                 safe_init=True):
        StateElement.__init__(self, parent)
        self._from_state = from_state
        self._from_key = from_key
        self._to_state = to_state
        self._to_key = to_key
        self._data_flow_id = data_flow_id

    from_state = property(lambda self: self._from_state)
    from_key = property(lambda self: self._from_key)
    to_state = property(lambda self: self._to_state)
    to_key = property(lambda self: self._to_key)
    data_flow_id = property(lambda self: self._data_flow_id)
    state_element_id = property(lambda self: self._data_flow_id)

    def __str__(self):
        return "Data flow - from_state: %s, from_key: %s, to_state: %s, to_key: %s, id: %s" % (
            self._from_state, self._from_key, self._to_state, self._to_key, self._data_flow_id)
