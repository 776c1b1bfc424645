"""`rafcon.core.state_elements.data_flow`: `DataFlow`. One read from a container changes it when its ends are
set (`data_flow.to_key = ...`, `modify_origin`, `modify_target`)."""

from rafcon.core.id_generator import generate_data_flow_id
from rafcon.core.state_elements.state_element import StateElement


def _check_ends(from_state, from_key, to_state, to_key):
    """RAFCON's type checks of a data flow's ends (`ValueError`)."""
    for value, what in ((from_state, "from_state must be a string"), (to_state, "to_state must be a string")):
        if not isinstance(value, str):
            raise ValueError(what)
    for value, what in ((from_key, "from_key must be of type int"), (to_key, "to_key must be of type int")):
        if not isinstance(value, int):
            raise ValueError(what)


class DataFlow(StateElement):
    def __init__(self, from_state=None, from_key=None, to_state=None, to_key=None, data_flow_id=None, parent=None,
                 safe_init=True):
        StateElement.__init__(self, None, safe_init)
        if data_flow_id is None:
            data_flow_id = generate_data_flow_id()
        elif not isinstance(data_flow_id, int):
            raise ValueError("data_flow_id must be of type int")
        if safe_init:
            _check_ends(from_state, from_key, to_state, to_key)
        self._data_flow_id = data_flow_id
        self._from_state = from_state
        self._from_key = from_key
        self._to_state = to_state
        self._to_key = to_key
        self._set_parent(parent)

    @classmethod
    def _of(cls, parent, from_state, from_key, to_state, to_key, data_flow_id):
        f = cls._make(parent)
        f._data_flow_id = data_flow_id
        f._from_state = from_state
        f._from_key = from_key
        f._to_state = to_state
        f._to_key = to_key
        return f

    def _change(self, from_state, from_key, to_state, to_key):
        _check_ends(from_state, from_key, to_state, to_key)
        owner = self._owner()
        if owner is not None:
            owner._modify_data_flow(self._data_flow_id, from_state, from_key, to_state, to_key)
        self._from_state, self._from_key, self._to_state, self._to_key = from_state, from_key, to_state, to_key

    from_state = property(lambda self: self._from_state,
                          lambda self, v: self._change(v, self._from_key, self._to_state, self._to_key))
    from_key = property(lambda self: self._from_key,
                        lambda self, v: self._change(self._from_state, v, self._to_state, self._to_key))
    to_state = property(lambda self: self._to_state,
                        lambda self, v: self._change(self._from_state, self._from_key, v, self._to_key))
    to_key = property(lambda self: self._to_key,
                      lambda self, v: self._change(self._from_state, self._from_key, self._to_state, v))
    data_flow_id = property(lambda self: self._data_flow_id)
    state_element_id = property(lambda self: self._data_flow_id)

    def modify_origin(self, from_state, from_key):
        self._change(from_state, from_key, self._to_state, self._to_key)

    def modify_target(self, to_state, to_key):
        self._change(self._from_state, self._from_key, to_state, to_key)

    def to_dict(self):
        return {"data_flow_id": self._data_flow_id, "from_state": self._from_state, "from_key": self._from_key,
                "to_state": self._to_state, "to_key": self._to_key}

    def __str__(self):
        return "Data flow - from_state: %s, from_key: %s, to_state: %s, to_key: %s, id: %s" % (
            self._from_state, self._from_key, self._to_state, self._to_key, self._data_flow_id)

    def __copy__(self):
        return DataFlow._of(None, self._from_state, self._from_key, self._to_state, self._to_key,
                            self._data_flow_id)

    def __deepcopy__(self, memo=None):
        return self.__copy__()
