"""`rafcon.core.state_elements.transition`: `Transition`."""

from rafcon.core.state_elements.state_element import StateElement


class Transition(StateElement):
    def __init__(self, from_state=None, from_outcome=None, to_state=None, to_outcome=None, transition_id=None,
                 parent=None, safe_init=True):
        StateElement.__init__(self, parent)
        self._from_state = from_state
        self._from_outcome = from_outcome
        self._to_state = to_state
        self._to_outcome = to_outcome
        self._transition_id = transition_id

    from_state = property(lambda self: self._from_state)
    from_outcome = property(lambda self: self._from_outcome)
    to_state = property(lambda self: self._to_state)
    to_outcome = property(lambda self: self._to_outcome)
    transition_id = property(lambda self: self._transition_id)
    state_element_id = property(lambda self: self._transition_id)

    def __str__(self):
        return "Transition - from_state: %s, from_outcome: %s, to_state: %s, to_outcome: %s, id: %s" % (
            self._from_state, self._from_outcome, self._to_state, self._to_outcome, self._transition_id)
