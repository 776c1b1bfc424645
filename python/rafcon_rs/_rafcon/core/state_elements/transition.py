"""`rafcon.core.state_elements.transition`: `Transition`. One read from a container changes it when its ends
are set (`transition.to_state = ...`, `modify_origin`, `modify_target`)."""

from rafcon.core.id_generator import generate_transition_id
from rafcon.core.state_elements.state_element import StateElement


def _check_ends(from_state, from_outcome, to_state, to_outcome):
    """RAFCON's type checks of a transition's ends (`ValueError`); each may be None."""
    for value, what in ((from_state, "from_state must be a string"), (to_state, "to_state must be a string")):
        if value is not None and not isinstance(value, str):
            raise ValueError(what)
    for value, what in ((from_outcome, "from_outcome must be of type int"),
                        (to_outcome, "to_outcome must be of type int")):
        if value is not None and not isinstance(value, int):
            raise ValueError(what)


class Transition(StateElement):
    def __init__(self, from_state, from_outcome, to_state, to_outcome, transition_id, parent=None, safe_init=True):
        StateElement.__init__(self, None, safe_init)
        if transition_id is None:
            transition_id = generate_transition_id()
        elif not isinstance(transition_id, int):
            raise TypeError("transition_id must be of type int")
        elif safe_init:
            # RAFCON compat: RAFCON checks the ends only when an id is given (its checks sit in that branch)
            _check_ends(from_state, from_outcome, to_state, to_outcome)
        self._transition_id = transition_id
        self._from_state = from_state
        self._from_outcome = from_outcome
        self._to_state = to_state
        self._to_outcome = to_outcome
        self._set_parent(parent)

    @classmethod
    def _of(cls, parent, from_state, from_outcome, to_state, to_outcome, transition_id):
        t = cls._make(parent)
        t._transition_id = transition_id
        t._from_state = from_state
        t._from_outcome = from_outcome
        t._to_state = to_state
        t._to_outcome = to_outcome
        return t

    def _change(self, from_state, from_outcome, to_state, to_outcome):
        _check_ends(from_state, from_outcome, to_state, to_outcome)
        owner = self._owner()
        if owner is not None:
            owner._modify_transition(self._transition_id, from_state, from_outcome, to_state, to_outcome)
        self._from_state, self._from_outcome, self._to_state, self._to_outcome = (
            from_state, from_outcome, to_state, to_outcome)

    from_state = property(lambda self: self._from_state,
                          lambda self, v: self._change(v, self._from_outcome, self._to_state, self._to_outcome))
    from_outcome = property(lambda self: self._from_outcome,
                            lambda self, v: self._change(self._from_state, v, self._to_state, self._to_outcome))
    to_state = property(lambda self: self._to_state,
                        lambda self, v: self._change(self._from_state, self._from_outcome, v, self._to_outcome))
    to_outcome = property(lambda self: self._to_outcome,
                          lambda self, v: self._change(self._from_state, self._from_outcome, self._to_state, v))
    transition_id = property(lambda self: self._transition_id)
    state_element_id = property(lambda self: self._transition_id)

    def modify_origin(self, from_state, from_outcome):
        self._change(from_state, from_outcome, self._to_state, self._to_outcome)

    def modify_target(self, to_state, to_outcome=None):
        self._change(self._from_state, self._from_outcome, to_state, to_outcome)

    def to_dict(self):
        return {"transition_id": self._transition_id, "from_state": self._from_state,
                "from_outcome": self._from_outcome, "to_state": self._to_state, "to_outcome": self._to_outcome}

    def __str__(self):
        return "Transition - from_state: %s, from_outcome: %s, to_state: %s, to_outcome: %s, id: %s" % (
            self._from_state, self._from_outcome, self._to_state, self._to_outcome, self._transition_id)

    def __copy__(self):
        return Transition._of(None, self._from_state, self._from_outcome, self._to_state, self._to_outcome,
                              self._transition_id)

    def __deepcopy__(self, memo=None):
        return self.__copy__()
