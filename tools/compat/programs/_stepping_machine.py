"""The machine the stepping programs walk through: root ROOTXX runs A, then hierarchy C (C1, C2), then D; every
execution state counts its runs in a global variable named after its id."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine


def counting(sid):
    s = ExecutionState(sid, state_id=sid)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('%s', gvm.get_variable('%s', default=0) + 1)\n"
                     "    return 0\n") % (sid, sid)
    return s


def machine():
    root = HierarchyState("root", state_id="ROOTXX")
    c = HierarchyState("C", state_id="CCCCCC")
    for s in (counting("CONEXX"), counting("CTWOXX")):
        c.add_state(s)
    c.set_start_state("CONEXX")
    c.add_transition("CONEXX", 0, "CTWOXX", None)
    c.add_transition("CTWOXX", 0, "CCCCCC", 0)
    for s in (counting("AAAAAA"), c, counting("DDDDDD")):
        root.add_state(s)
    root.set_start_state("AAAAAA")
    root.add_transition("AAAAAA", 0, "CCCCCC", None)
    root.add_transition("CCCCCC", 0, "DDDDDD", None)
    root.add_transition("DDDDDD", 0, "ROOTXX", 0)
    return StateMachine(root)
