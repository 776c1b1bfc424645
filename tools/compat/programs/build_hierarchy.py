"""A hierarchy built through the API: children, start state, transitions and data flows with their ids."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import show, tree

root = HierarchyState("Pick and place", state_id="ROOTPP")
root.add_input_data_port("object", "str", "cup")
root.add_output_data_port("done", "bool", False)
root.add_outcome("failed")
kids = []
for sid, name in [("DETECT", "Detect"), ("GRASPS", "Grasp"), ("PLACEX", "Place")]:
    st = ExecutionState(name, state_id=sid)
    st.add_input_data_port("object", "str")
    st.add_output_data_port("ok", "bool")
    show("add_state", name, "->", root.add_state(st))
    kids.append(st)
show("set_start_state ->", root.set_start_state(kids[0]))
show("start state id", root.start_state_id, "get_start_state", root.get_start_state().name)
show("t1 ->", root.add_transition("DETECT", 0, "GRASPS", None))
show("t2 ->", root.add_transition("GRASPS", 0, "PLACEX", None))
show("t3 ->", root.add_transition("PLACEX", 0, "ROOTPP", 0))
show("t4 ->", root.add_transition("GRASPS", -1, "ROOTPP", 1))
show("t5 with id 50 ->", root.add_transition("DETECT", -1, "ROOTPP", -1, transition_id=50))
for k in kids:
    show("df ->", root.add_data_flow("ROOTPP", 0, k.state_id, 0))
show("df out ->", root.add_data_flow("PLACEX", 1, "ROOTPP", 1))
show("df with id 70 ->", root.add_data_flow("DETECT", 1, "ROOTPP", 1, data_flow_id=70))
tree(root)
sm = StateMachine(root)
show("machine root is root", sm.root_state is root, "root parent is sm", root.parent is sm)
show("child parent is root", kids[1].parent is root)
show("child path", kids[1].get_path(), "by name", kids[1].get_path(by_name=True))
show("sm state by path", sm.get_state_by_path("ROOTPP/PLACEX").name)
show("root by path", sm.get_state_by_path("ROOTPP").name)
t = root.get_transition_for_outcome(kids[1], kids[1].outcomes[0])
show("transition for Grasp.success", t.transition_id, t.to_state, t.to_outcome)
t = root.get_transition_for_outcome(kids[2], kids[2].outcomes[-1])
show("transition for Place.aborted", t)
show("counts", len(root.states), len(root.transitions), len(root.data_flows))
