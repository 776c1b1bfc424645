"""`rafcon.core.state_elements.logical_port`: `Outcome` (`outcome_id`, `name`) and `Income`."""

from rafcon.core.state_elements.state_element import StateElement


class LogicalPort(StateElement):
    pass


class Income(LogicalPort):
    def __str__(self):
        return "Income"


class Outcome(LogicalPort):
    def __init__(self, outcome_id=None, name=None, parent=None, safe_init=True):
        if not isinstance(outcome_id, int):
            raise TypeError("outcome_id must be of type int")
        LogicalPort.__init__(self, parent)
        self._outcome_id = outcome_id
        self._name = name

    @property
    def outcome_id(self):
        return self._outcome_id

    @property
    def name(self):
        return self._name

    @property
    def state_element_id(self):
        return self._outcome_id

    def __str__(self):
        return "Outcome '{0}' [{1}]".format(self.name, self.outcome_id)

    def __copy__(self):
        return self.__class__(self._outcome_id, self._name)

    def __deepcopy__(self, memo=None):
        return self.__copy__()
