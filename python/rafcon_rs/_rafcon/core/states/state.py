"""`rafcon.core.states.state`: `State`, the base of every state class.

A `State` object is one of three things (the Rust base `StateCore` holds which):
* `self` of a running script — its flags, waits, inputs and outputs are those of that run;
* another state of a running machine (`self.parent`, `get_previously_executed_state()`,
  `self.parent.states[...]`) — read from the machine as it is now; containers can be changed
  (`add_state`, `add_transition`, ...), each change a live edit of the machine;
* a new state made by a script (`ExecutionState("name")`), to be added to a running container.
"""

from enum import Enum

from rafcon_rs import _native
from rafcon.core.state_elements.state_element import ComparedByText

StateType = Enum("STATE_TYPE", "EXECUTION HIERARCHY BARRIER_CONCURRENCY PREEMPTION_CONCURRENCY LIBRARY DECIDER_STATE")
StateExecutionStatus = Enum("STATE_EXECUTION_STATE", "INACTIVE ACTIVE EXECUTE_CHILDREN WAIT_FOR_NEXT_STATE")

PATH_SEPARATOR = "/"


class State(ComparedByText, _native.StateCore):
    """The members every state has. Most are implemented by `StateCore` (docs/scripts.md lists them)."""

    # The attribute dict and weak references come from StateCore (made only when used: a `self` is made for
    # every run); every state class declares empty slots so that Python adds no dict of its own.
    __slots__ = ()

    # the model's state type this class makes (None: abstract)
    _kind = None

    def __new__(cls, *args, **kwargs):
        return _native.StateCore.__new__(cls)

    def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None, income=None,
                 outcomes=None, parent=None, safe_init=True):
        kind = type(self)._kind
        if kind is None:
            raise TypeError("%s cannot be instantiated: make one of its subclasses" % type(self).__name__)
        self._detach(kind, None if name is None else str(name), state_id)
        for port in (input_data_ports or {}).values():
            self.add_input_data_port(port.name, port.data_type, port.default_value, port.data_port_id)
        for port in (output_data_ports or {}).values():
            self.add_output_data_port(port.name, port.data_type, port.default_value, port.data_port_id)
        if outcomes is not None:
            self._set_outcomes([(o.outcome_id, o.name) for o in outcomes.values()])

    def __str__(self):
        return "{2} with name '{0}' and id '{1}'".format(self.name, self.state_id, type(self).__name__)

    def __repr__(self):
        return "<%s>" % self

    @property
    def state_execution_status(self):
        return StateExecutionStatus[self._status()]

    @property
    def active(self):
        return self.state_execution_status is not StateExecutionStatus.INACTIVE

    @property
    def is_root_state_of_library(self):
        from rafcon.core.states.library_state import LibraryState
        return isinstance(self.parent, LibraryState)

    def get_io_data_port_id_from_name_and_type(self, name, data_port_type, throw_exception=True):
        from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
        if data_port_type is InputDataPort:
            ports = self.input_data_ports
        elif data_port_type is OutputDataPort:
            ports = self.output_data_ports
        else:
            raise ValueError("Invalid data_port_type")
        for port_id, port in ports.items():
            if port.name == name:
                return port_id
        if throw_exception:
            raise AttributeError("Name '{0}' is not in {1}".format(name, data_port_type.__name__))
        return None

    def get_data_port_by_id(self, data_port_id):
        for ports in (self.input_data_ports, self.output_data_ports):
            if data_port_id in ports:
                return ports[data_port_id]
        return None

    def get_data_port_ids(self):
        return list(self.input_data_ports) + list(self.output_data_ports)
