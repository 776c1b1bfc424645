"""Wrong argument types to the editing API: the exception class, and the model unchanged after."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import show, tree, try_call

root = HierarchyState("root", state_id="ROOTWT")
a = ExecutionState("a", state_id="AAAAAA")
a.add_input_data_port("i", "int", 0)
a.add_output_data_port("o", "int", 0)
root.add_state(a)
other = ExecutionState("not a child", state_id="OTHERX")
try_call("set_start_state of a non-child state", root.set_start_state, other)
try_call("add_transition with outcome name", root.add_transition, "AAAAAA", "success", "ROOTWT", 0)
try_call("add_transition with state object", root.add_transition, a, 0, "ROOTWT", 0)
try_call("add_data_flow with port names", root.add_data_flow, "AAAAAA", "o", "AAAAAA", "i")
try_call("add_input_data_port with a type object", a.add_input_data_port, "t", int, 1)
try_call("add_outcome with int name", a.add_outcome, 5)
try_call("add_scoped_variable with list name", root.add_scoped_variable, ["n"], "int")
try_call("StateMachine of a non-state", StateMachine, "root")
try_call("remove_state with a state object", root.remove_state, a)
try_call("group_states with unknown id", root.group_states, ["NOPEXX"])
try_call("ungroup an execution state", root.ungroup_state, "AAAAAA")
try_call("get_transition_for_outcome of a non-child", root.get_transition_for_outcome, other, other.outcomes[0])
show("-- model after")
tree(root)
