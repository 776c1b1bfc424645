"""`rafcon.core.state_elements.logical_port`: `Outcome` (`outcome_id`, `name`) and `Income`."""

from rafcon.core.state_elements.state_element import StateElement


class LogicalPort(StateElement):
    def __init__(self, parent=None, safe_init=True):
        if type(self) is LogicalPort:
            raise RuntimeError("The class LogicalPort is only a base class and must not be instantiated")
        StateElement.__init__(self, parent, safe_init)


class Income(LogicalPort):
    def __init__(self, parent=None, safe_init=True):
        LogicalPort.__init__(self, parent, safe_init)

    def __str__(self):
        return "Income"

    @property
    def state_element_id(self):
        return 0

    def __copy__(self):
        return Income()

    def __deepcopy__(self, memo=None):
        return Income()


class Outcome(LogicalPort):
    def __init__(self, outcome_id=None, name=None, parent=None, safe_init=True):
        if not isinstance(outcome_id, int):
            raise TypeError("outcome_id must be of type int")
        LogicalPort.__init__(self, parent, safe_init)
        self._outcome_id = outcome_id
        if safe_init and name is not None and not isinstance(name, str):
            raise TypeError("name must be of type str")
        self._name = name

    @classmethod
    def _of(cls, parent, outcome_id, name):
        o = cls._make(parent)
        o._outcome_id = outcome_id
        o._name = name
        return o

    @property
    def outcome_id(self):
        return self._outcome_id

    @property
    def name(self):
        return self._name

    @name.setter
    def name(self, name):
        if not isinstance(name, str):
            raise TypeError("name must be of type str")
        owner = self._owner()
        if owner is not None:
            owner._rename_outcome(self._outcome_id, name)
        self._name = name

    @property
    def state_element_id(self):
        return self._outcome_id

    def to_dict(self):
        return {"outcome_id": self._outcome_id, "name": self._name}

    def __str__(self):
        return "Outcome '{0}' [{1}]".format(self.name, self.outcome_id)

    def __copy__(self):
        return Outcome._of(None, self._outcome_id, self._name)

    def __deepcopy__(self, memo=None):
        return self.__copy__()
