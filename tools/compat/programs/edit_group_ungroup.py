"""group_states and ungroup_state: the new hierarchy, its ports and the connections moved into and around it.
The id of the grouping state is random in RAFCON: printed as <idN>."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import Ids, show, tree

root = HierarchyState("root", state_id="ROOTGG")
root.add_input_data_port("x", "int", 1)
root.add_output_data_port("y", "int", 0)
root.add_scoped_variable("acc", "int", 0)
for sid in ("AAAAAA", "BBBBBB", "CCCCCC", "DDDDDD"):
    s = ExecutionState(sid, state_id=sid)
    s.add_input_data_port("in", "int", 0)
    s.add_output_data_port("out", "int", 0)
    root.add_state(s)
root.set_start_state("AAAAAA")
root.add_transition("AAAAAA", 0, "BBBBBB", None)
root.add_transition("BBBBBB", 0, "CCCCCC", None)
root.add_transition("CCCCCC", 0, "DDDDDD", None)
root.add_transition("DDDDDD", 0, "ROOTGG", 0)
root.add_data_flow("ROOTGG", 0, "AAAAAA", 0)
root.add_data_flow("AAAAAA", 1, "BBBBBB", 0)
root.add_data_flow("BBBBBB", 1, "CCCCCC", 0)
root.add_data_flow("CCCCCC", 1, "DDDDDD", 0)
root.add_data_flow("DDDDDD", 1, "ROOTGG", 1)
root.add_data_flow("BBBBBB", 1, "ROOTGG", 2)
sm = StateMachine(root)
ids = Ids(["ROOTGG", "AAAAAA", "BBBBBB", "CCCCCC", "DDDDDD"])
group = root.group_states(["BBBBBB", "CCCCCC"])
show("group_states returned", type(group).__name__, ids(group.state_id), repr(group.name))
tree(root, ids)
show("-- ungroup")
root.ungroup_state(group.state_id)
tree(root, ids)
