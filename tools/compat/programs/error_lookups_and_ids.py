"""Looking up what is not there, and ids that do not fit: state paths (state machine and state), machine ids of
the manager, children and elements by id, a state added twice or to a second parent, outcomes and ports
looked up by a wrong kind of key; the class RAFCON raises (or what it returns) and the model after."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort

import rafcon.core.singleton as core
from _helpers import fmt, setup, show, tree, try_call

setup()
root = HierarchyState("root", state_id="ROOTLI")
inner = HierarchyState("inner", state_id="INNERX")
a = ExecutionState("a", state_id="AAAAAA")
a.add_input_data_port("x", "int", 1)
a.add_output_data_port("y", "int", 2)
inner.add_state(a)
root.add_state(inner)
sm = StateMachine(root)
manager = core.state_machine_manager
manager.add_state_machine(sm)

show("path found:", sm.get_state_by_path("ROOTLI/INNERX/AAAAAA").name)
try_call("state machine: unknown path", sm.get_state_by_path, "ROOTLI/NOPEXX")
try_call("state machine: unknown path as check", sm.get_state_by_path, "ROOTLI/NOPEXX", True)
try_call("state machine: wrong root", sm.get_state_by_path, "OTHERX/INNERX")
try_call("state: get_state_by_path", getattr, root, "get_state_by_path")
show("get_path", a.get_path(), "by name", a.get_path(by_name=True))
try_call("child by unknown id", lambda: root.states["NOPEXX"])
try_call("manager: unknown machine id", manager.get_state_machine, 99)
try_call("manager: remove unknown machine id", manager.remove_state_machine, 99)
try_call("manager: machine added twice", manager.add_state_machine, sm)
try_call("manager: a non-machine", manager.add_state_machine, root)
show("manager ids", sorted(manager.state_machines))
try_call("add a state that has a parent to another container", root.add_state, a)
try_call("get_data_port unknown", inner.get_data_port, "AAAAAA", 99)
try_call("get_data_port of an input", lambda: type(inner.get_data_port("AAAAAA", 0)).__name__)
try_call("get_io_data_port_id output port", a.get_io_data_port_id_from_name_and_type, "y", OutputDataPort)
try_call("get_io_data_port_id with an input name as output", a.get_io_data_port_id_from_name_and_type,
         "x", OutputDataPort)
try_call("get_io_data_port_id with a wrong type", a.get_io_data_port_id_from_name_and_type, "x", int)
try_call("outcome by a name string", lambda: a.outcomes["success"])
try_call("get_outcome of an unknown state", inner.get_outcome, "NOPEXX", 0)
try_call("get_outcome unknown id", inner.get_outcome, "AAAAAA", 7)
try_call("get_data_port of the container", inner.get_data_port, "INNERX", 0)
try_call("get_scoped_variable_from_name of an execution state", getattr, a, "get_scoped_variable_from_name")
show("-- model after")
tree(root)
