"""group_states and ungroup_state in the harder cases: two sources into one grouped port and one source into
two grouped ports, outputs of the group read twice outside, several exits (an aborted one among them), the
start state grouped, a scoped variable whose name the parent has when ungrouping, ungrouping a barrier state
(its decider goes), and the transition ids both draw from RAFCON's counters."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import Ids, show, tree


def ex(sid, inputs=("in",), outputs=("out",), outcomes=()):
    s = ExecutionState(sid, state_id=sid)
    for n in inputs:
        s.add_input_data_port(n, "int", 0)
    for n in outputs:
        s.add_output_data_port(n, "int", 0)
    for o in outcomes:
        s.add_outcome(o)
    return s


root = HierarchyState("root", state_id="ROOTGC")
root.add_input_data_port("x", "int", 1)
root.add_output_data_port("y", "int", 0)
root.add_output_data_port("z", "int", 0)
root.add_scoped_variable("acc", "int", 0)
for s in (ex("SRCONE"), ex("SRCTWO"), ex("GRPONE", ("a", "b"), ("out",), ("fail",)), ex("GRPTWO", ("in",), ("r",)),
          ex("AFTERX")):
    root.add_state(s)
root.set_start_state("GRPONE")
root.add_transition("GRPONE", 0, "GRPTWO", None)
root.add_transition("GRPONE", 1, "AFTERX", None)
root.add_transition("GRPONE", -1, "ROOTGC", -1)
root.add_transition("GRPTWO", 0, "SRCONE", None)
root.add_transition("GRPTWO", -1, "ROOTGC", -1)
root.add_transition("SRCONE", 0, "SRCTWO", None)
root.add_transition("SRCTWO", 0, "AFTERX", None)
root.add_transition("AFTERX", 0, "ROOTGC", 0)
root.add_data_flow("SRCONE", 1, "GRPONE", 0)
root.add_data_flow("SRCTWO", 1, "GRPONE", 0)
root.add_data_flow("ROOTGC", 0, "GRPONE", 1)
root.add_data_flow("ROOTGC", 0, "GRPTWO", 0)
root.add_data_flow("GRPTWO", 1, "ROOTGC", 2)
root.add_data_flow("GRPTWO", 1, "ROOTGC", 3)
root.add_data_flow("GRPONE", 2, "AFTERX", 0)
root.add_data_flow("GRPTWO", 1, "ROOTGC", 1)
ids = Ids(["ROOTGC", "SRCONE", "SRCTWO", "GRPONE", "GRPTWO", "AFTERX"])
show("transitions before", sorted(root.transitions))
g = root.group_states(["GRPONE", "GRPTWO"])
show("group", ids(g.state_id), "start of root", ids(root.start_state_id))
tree(root, ids)
from rafcon.core.id_generator import generate_transition_id
show("next transition id drawn", generate_transition_id())
show("-- a scoped variable of the group named as one of the root")
g.add_scoped_variable("acc", "str", "inner")
g.add_scoped_variable("own", "float", 1.5)
gid = g.state_id
root.ungroup_state(gid)
show("scoped", sorted((k, v.name if not v.name.startswith(gid) else "<group id>" + v.name[6:])
                      for k, v in root.scoped_variables.items()))
# the name embeds the random id of the group: renamed before the tree is printed
for v in root.scoped_variables.values():
    if v.name.startswith(gid):
        v.name = "group_" + v.name[6:]
tree(root, ids)
show("-- ungroup a barrier")
bar = BarrierConcurrencyState("bar", state_id="BARRIE")
bar.add_input_data_port("i", "int", 0)
bar.add_state(ex("BONEXX"))
bar.add_state(ex("BTWOXX"))
bar.add_data_flow("BARRIE", 0, "BONEXX", 0)
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
outer = HierarchyState("outer", state_id="OUTERX")
outer.add_input_data_port("v", "int", 3)
outer.add_state(bar)
outer.set_start_state("BARRIE")
outer.add_transition("BARRIE", 0, "OUTERX", 0)
outer.add_data_flow("OUTERX", 0, "BARRIE", 0)
outer.ungroup_state("BARRIE")
tree(outer)
