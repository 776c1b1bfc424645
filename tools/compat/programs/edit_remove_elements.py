"""Removing states, transitions, data flows, ports and outcomes: what goes with them."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import show, tree


def machine():
    root = HierarchyState("root", state_id="ROOTXX")
    root.add_input_data_port("a", "int", 1)
    root.add_output_data_port("b", "int", 0)
    for sid in ("FIRSTX", "SECOND", "THIRDX"):
        s = ExecutionState(sid.lower(), state_id=sid)
        s.add_input_data_port("i", "int", 0)
        s.add_output_data_port("o", "int", 0)
        s.add_outcome("other")
        root.add_state(s)
    root.set_start_state("FIRSTX")
    root.add_transition("FIRSTX", 0, "SECOND", None)
    root.add_transition("FIRSTX", 1, "THIRDX", None)
    root.add_transition("SECOND", 0, "THIRDX", None)
    root.add_transition("SECOND", 1, "ROOTXX", 0)
    root.add_transition("THIRDX", 0, "ROOTXX", 0)
    root.add_data_flow("ROOTXX", 0, "FIRSTX", 0)
    root.add_data_flow("FIRSTX", 1, "SECOND", 0)
    root.add_data_flow("SECOND", 1, "THIRDX", 0)
    root.add_data_flow("THIRDX", 1, "ROOTXX", 1)
    return root


root = machine()
tree(root)
show("-- remove state SECOND")
root.remove_state("SECOND")
tree(root)
show("-- remove transition of FIRSTX.other")
tid = root.get_transition_for_outcome(root.states["FIRSTX"], root.states["FIRSTX"].outcomes[1]).transition_id
root.remove_transition(tid)
show("-- remove data flow into root output")
did = [d for d, f in root.data_flows.items() if f.to_state == "ROOTXX"][0]
root.remove_data_flow(did)
tree(root)
show("-- remove output port of THIRDX, input port of FIRSTX (connected)")
root2 = machine()
root2.states["THIRDX"].remove_output_data_port(1)
root2.states["FIRSTX"].remove_input_data_port(0)
tree(root2)
show("-- remove outcome 'other' of SECOND, root input port")
root2.states["SECOND"].remove_outcome(1)
root2.remove_input_data_port(0)
tree(root2)
show("-- remove the start state")
root2.remove_state("FIRSTX")
show("start state id", root2.start_state_id)
tree(root2)
