"""Looking things up in a model: get_io_data_port_id_from_name_and_type (with throw_exception=False),
get_data_port_by_id, get_data_port, get_outcome, get_start_state, get_scoped_variable_from_name, states'
parents and the is_root_state flags."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
from rafcon.core.state_elements.scope import ScopedVariable
from rafcon.core.state_machine import StateMachine

from _helpers import show, try_call

root = HierarchyState("root", state_id="ROOTLK")
root.add_input_data_port("in", "int", 1)
root.add_scoped_variable("mem", "str", "m")
a = ExecutionState("a", state_id="AAAAAA")
a.add_input_data_port("x", "float", 0.0)
a.add_output_data_port("x", "float", 0.0)
a.add_outcome("other")
root.add_state(a)
sm = StateMachine(root)
show("x input", a.get_io_data_port_id_from_name_and_type("x", InputDataPort))
show("x output", a.get_io_data_port_id_from_name_and_type("x", OutputDataPort))
show("missing, no throw", a.get_io_data_port_id_from_name_and_type("nope", InputDataPort, throw_exception=False))
try_call("scoped variable type on an execution state", a.get_io_data_port_id_from_name_and_type, "x",
         ScopedVariable)
p = a.get_data_port_by_id(1)
show("get_data_port_by_id(1)", type(p).__name__, p.name)
show("get_data_port_by_id(9)", a.get_data_port_by_id(9))
sv = root.get_data_port_by_id(1)
show("root port 1", type(sv).__name__, sv.name)
dp = root.get_data_port("AAAAAA", 0)
show("get_data_port(AAAAAA, 0)", type(dp).__name__, dp.name, dp.parent is a)
show("get_data_port(ROOTLK, 1)", type(root.get_data_port("ROOTLK", 1)).__name__)
show("get_outcome", root.get_outcome("AAAAAA", 1).name, root.get_outcome("AAAAAA", 7))
show("get_start_state without one", root.get_start_state())
root.set_start_state(a)
show("get_start_state", root.get_start_state().state_id, "start_state_id", root.start_state_id)
show("scoped by name", root.get_scoped_variable_from_name("mem"))
show("roots", root.is_root_state, a.is_root_state, "parents", root.parent is sm, a.parent is root)
show("state in container", "AAAAAA" in root.states, "outcome ids", sorted(a.outcomes))
