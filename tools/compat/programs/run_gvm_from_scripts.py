"""Global variables between a program and its machine's scripts: a `$name` input default of a variable that does
not exist, a typed variable a script sets with a wrong type (the state aborts with the TypeError), an object
shared per reference (the program sees the script's change in place), a variable a script deletes, keys
starting with a prefix, and a lock a script takes and leaves for the program to see."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, run, setup, show

setup()
gvm = core.global_variable_manager
shared = {"items": [1]}
gvm.set_variable("shared", shared, per_reference=True)
gvm.set_variable("typed", 1, data_type=int)
gvm.set_variable("doomed", "x")
gvm.set_variable("robot.speed", 1.0)
gvm.set_variable("robot.arm", "left")

root = HierarchyState("root", state_id="ROOTGS")
root.add_output_data_port("error", "object", None)
reader = ExecutionState("reader", state_id="READER")
reader.add_input_data_port("missing", "int", "$no_such_variable")
reader.add_output_data_port("seen", "str", "")
reader.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                      "    outputs['seen'] = repr(inputs['missing'])\n"
                      "    gvm.get_variable('shared', per_reference=True)['items'].append(2)\n"
                      "    gvm.delete_variable('doomed')\n"
                      "    gvm.set_variable('prefixed', sorted(gvm.get_all_keys_starting_with('robot')))\n"
                      "    gvm.set_variable('kept_key', gvm.lock_variable('robot.arm'))\n"
                      "    return 0\n")
writer = ExecutionState("writer", state_id="WRITER")
writer.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                      "    gvm.set_variable('typed', 'not an int')\n"
                      "    return 0\n")
root.add_state(reader)
root.add_state(writer)
root.set_start_state(reader)
root.add_transition("READER", 0, "WRITER", None)
root.add_transition("WRITER", 0, "ROOTGS", 0)
sm = run(StateMachine(root))
out = dict(root.output_data)
show("root", outcome(root), "writer", outcome(writer), "error", type(out.get("error")).__name__)
show("reader saw", fmt(dict(reader.output_data)))
show("shared in place", fmt(shared), "same object", gvm.get_variable("shared", per_reference=True) is shared)
show("doomed exists", gvm.variable_exist("doomed"), "typed", gvm.get_variable("typed"))
show("prefixed", fmt(gvm.get_variable("prefixed")))
show("robot.arm locked after the run", gvm.is_locked("robot.arm"))
key = gvm.get_variable("kept_key")
show("unlock with the script's key", gvm.unlock_variable("robot.arm", key), gvm.is_locked("robot.arm"))
show("ran", executed(sm))
