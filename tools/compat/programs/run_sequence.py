"""A sequence built and run as RAFCON's core tests do: the root's outputs and final outcome, each child's
output_data and final outcome, the execution states run in order, execution statuses before and after."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.state import StateExecutionStatus
from rafcon.core.state_machine import StateMachine

from _helpers import executed, fmt, outcome, result, run, setup, show

setup()
root = HierarchyState("Sequence", state_id="SEQUEN")
root.add_input_data_port("a", "int", 5)
root.add_output_data_port("sum", "int", 0)
root.add_output_data_port("text", "str", "")
add = ExecutionState("Add", state_id="ADDXXX")
add.add_input_data_port("a", "int")
add.add_input_data_port("b", "int", 10)
add.add_output_data_port("r", "int")
add.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                   "    outputs['r'] = inputs['a'] + inputs['b']\n"
                   "    return 'success'\n")
fmt_ = ExecutionState("Format", state_id="FORMAT")
fmt_.add_input_data_port("n", "int")
fmt_.add_output_data_port("s", "str")
fmt_.add_output_data_port("unused", "int", 3)
fmt_.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    outputs['s'] = 'n=%d' % inputs['n']\n"
                    "    return 0\n")
root.add_state(add)
root.add_state(fmt_)
root.set_start_state(add)
root.add_transition("ADDXXX", 0, "FORMAT", None)
root.add_transition("FORMAT", 0, "SEQUEN", 0)
root.add_data_flow("SEQUEN", 0, "ADDXXX", 0)
root.add_data_flow("ADDXXX", 2, "FORMAT", 0)
root.add_data_flow("ADDXXX", 2, "SEQUEN", 1)
root.add_data_flow("FORMAT", 1, "SEQUEN", 2)
sm = StateMachine(root)
show("before: status", root.state_execution_status, "final outcome", outcome(root))
show("StateExecutionStatus members", [m.name for m in StateExecutionStatus])
run(sm)
result(sm)
show("executed:", executed(sm))
for s in (add, fmt_):
    show(s.name, "final outcome", outcome(s), "output data", fmt(dict(s.output_data)), "status",
         s.state_execution_status)
show("root status after", root.state_execution_status is StateExecutionStatus.INACTIVE)
