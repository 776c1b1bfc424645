"""`rafcon.core.state_elements.state_element`: the base of the state elements."""


class ComparedByText(object):
    """Compared as RAFCON compares its states and state elements: same class and the same text; hashed by
    identity."""

    __slots__ = ()

    def __hash__(self):
        return id(self)

    def __eq__(self, other):
        if not isinstance(other, self.__class__):
            return False
        return str(self) == str(other)

    def __ne__(self, other):
        return not self.__eq__(other)


class StateElement(ComparedByText):
    def __init__(self, parent=None, safe_init=True):
        self._parent = parent

    @property
    def parent(self):
        return self._parent
