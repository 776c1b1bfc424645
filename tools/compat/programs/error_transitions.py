"""Invalid transitions raise (class name printed) and leave the model as it was."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import show, tree, try_call

root = HierarchyState("root", state_id="ROOTTT")
for sid in ("AAAAAA", "BBBBBB"):
    root.add_state(ExecutionState(sid, state_id=sid))
root.set_start_state("AAAAAA")
root.add_transition("AAAAAA", 0, "BBBBBB", None)
tree(root)
try_call("from unknown state", root.add_transition, "NOPEXX", 0, "BBBBBB", None)
try_call("to unknown state", root.add_transition, "AAAAAA", -1, "NOPEXX", None)
try_call("unknown outcome", root.add_transition, "AAAAAA", 5, "BBBBBB", None)
try_call("to unknown parent outcome", root.add_transition, "BBBBBB", 0, "ROOTTT", 9)
try_call("outcome already connected", root.add_transition, "AAAAAA", 0, "ROOTTT", 0)
try_call("both target state and outcome", root.add_transition, "BBBBBB", 0, "AAAAAA", 0)
try_call("neither target state nor outcome", root.add_transition, "BBBBBB", 0, None, None)
try_call("second start transition", root.add_transition, None, None, "BBBBBB", None)
try_call("duplicate transition id", root.add_transition, "BBBBBB", 0, "ROOTTT", 0, transition_id=2)
try_call("from the container itself with outcome", root.add_transition, "ROOTTT", 0, "AAAAAA", None)
try_call("to itself", root.add_transition, "BBBBBB", -1, "BBBBBB", None)
try_call("remove unknown transition", root.remove_transition, 999)
try_call("get_transition_for_outcome wrong types", root.get_transition_for_outcome, "AAAAAA", 0)
show("-- model after the failed calls")
tree(root)
show("valid one still works:", root.add_transition("BBBBBB", 0, "ROOTTT", 0))
