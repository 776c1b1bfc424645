"""What a script's return value and errors make of the outcome: names, ids, None, unknown names, unhashable
values, a syntax error, a script without execute, a script raising in a loop body of its own."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import outcome, run, setup, show

setup()
CASES = [
    ("name", "    return 'done'\n"),
    ("id", "    return 1\n"),
    ("success name", "    return 'success'\n"),
    ("zero", "    return 0\n"),
    ("aborted id", "    return -1\n"),
    ("preempted name", "    return 'preempted'\n"),
    ("none", "    return None\n"),
    ("no return", "    x = 1\n"),
    ("unknown name", "    return 'no such outcome'\n"),
    ("unknown id", "    return 42\n"),
    ("unhashable", "    return ['done']\n"),
    ("outcome object", "    return self.outcomes[1]\n"),
    ("float", "    return 1.0\n"),
    ("bool", "    return True\n"),
]
for label, body in CASES:
    s = ExecutionState(label, state_id="CASEXX")
    s.add_outcome("done")
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + body
    root = HierarchyState("root", state_id="ROOTRE")
    root.add_state(s)
    root.set_start_state(s)
    for oid in (0, 1):
        root.add_transition("CASEXX", oid, "ROOTRE", 0)
    sm = StateMachine(root)
    run(sm)
    err = s.output_data.get("error")
    show("%-15s state %-13s root %-10s error %s" % (label, outcome(s), outcome(root),
                                                    None if err is None else type(err).__name__))
for label, text in [("syntax error", "def execute(self, inputs, outputs, gvm)\n    return 0\n"),
                    ("no execute", "def run(self):\n    return 0\n"),
                    ("raises at import", "raise ImportError('missing module')\n"),
                    ("module level code", "VALUE = 3\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['v'] = VALUE\n    return 0\n")]:
    s = ExecutionState(label, state_id="CASEXX")
    s.add_output_data_port("v", "int", 0)
    s.script_text = text
    root = HierarchyState("root", state_id="ROOTRE")
    root.add_state(s)
    root.set_start_state(s)
    root.add_transition("CASEXX", 0, "ROOTRE", 0)
    sm = StateMachine(root)
    run(sm)
    err = s.output_data.get("error")
    show("%-17s state %-11s root %-11s error %s v %s" % (label, outcome(s), outcome(root),
                                                         None if err is None else type(err).__name__,
                                                         s.output_data.get("v")))
