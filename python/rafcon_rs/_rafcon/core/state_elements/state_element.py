"""`rafcon.core.state_elements.state_element`: the base of the state elements (outcomes, ports, scoped
variables, transitions, data flows).

An element read from a state (`state.outcomes[0]`, `container.transitions[3]`) belongs to that state: setting
one of its fields (`outcome.name = ...`, `port.default_value = ...`, `transition.to_state = ...`) changes the
state's machine, checked as every edit. An element made on its own (`Outcome(3, "x")`) is a plain value until
a state takes it."""

import weakref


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
    __slots__ = ("_parent_ref", "__weakref__", "__dict__")

    def __init__(self, parent=None, safe_init=True):
        if type(self) is StateElement:
            raise NotImplementedError
        self._set_parent(parent)

    @classmethod
    def _make(cls, parent):
        e = cls.__new__(cls)
        e._set_parent(parent)
        return e

    def _set_parent(self, parent):
        self._parent_ref = None if parent is None else weakref.ref(parent)

    @property
    def parent(self):
        ref = getattr(self, "_parent_ref", None)
        return None if ref is None else ref()

    @parent.setter
    def parent(self, parent):
        self._set_parent(parent)

    @property
    def core_element_id(self):
        return self.state_element_id

    def _owner(self):
        """The state this element belongs to, if it is one of a machine."""
        p = self.parent
        from rafcon.core.states.state import State
        return p if isinstance(p, State) else None

    def __copy__(self):
        raise NotImplementedError("__copy__ method of class StateElement has to be implemented")

    def __lt__(self, other):
        if isinstance(other, StateElement):
            if self.__class__ is other.__class__:
                return self.core_element_id < other.core_element_id
            return self.__class__.__name__ < other.__class__.__name__
        return NotImplemented
