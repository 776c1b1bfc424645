"""A loop through a scoped variable (a shorter "99 bottles"): scoped data written back each round, the run ends
through the exit outcome; root outputs and how often each state ran."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, result, run, setup, show

setup()
root = HierarchyState("Bottles", state_id="BOTTLE")
root.add_input_data_port("start", "int", 4)
root.add_output_data_port("left", "int", -1)
root.add_output_data_port("verses", "list", [])
root.add_outcome("the end")
sv = root.add_scoped_variable("bottles", "int", 99)
verses = root.add_scoped_variable("verses", "list", [])
sing = ExecutionState("Sing", state_id="SINGXX")
sing.add_input_data_port("bottles", "int")
sing.add_input_data_port("verses", "list")
sing.add_output_data_port("verses", "list")
sing.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    outputs['verses'] = inputs['verses'] + ['%d bottles' % inputs['bottles']]\n"
                    "    return 0\n")
dec = ExecutionState("Decimate", state_id="DECIMA")
dec.add_input_data_port("bottles", "int")
dec.add_output_data_port("bottles", "int")
dec.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                   "    outputs['bottles'] = inputs['bottles'] - 1\n"
                   "    gvm.set_variable('rounds', gvm.get_variable('rounds', default=0) + 1)\n"
                   "    return 0\n")
count = ExecutionState("Count", state_id="COUNTX")
count.add_input_data_port("bottles", "int")
count.add_outcome("==0")
count.add_outcome(">0")
count.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    return 2 if inputs['bottles'] > 0 else 1\n")
init = ExecutionState("Init", state_id="INITXX")
init.add_input_data_port("start", "int")
init.add_output_data_port("bottles", "int")
init.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    outputs['bottles'] = inputs['start']\n"
                    "    return 0\n")
for s in (init, sing, dec, count):
    root.add_state(s)
root.set_start_state(init)
root.add_transition("INITXX", 0, "SINGXX", None)
root.add_transition("SINGXX", 0, "DECIMA", None)
root.add_transition("DECIMA", 0, "COUNTX", None)
root.add_transition("COUNTX", 2, "SINGXX", None)
root.add_transition("COUNTX", 1, "BOTTLE", 1)
root.add_data_flow("BOTTLE", 0, "INITXX", 0)
root.add_data_flow("INITXX", 1, "BOTTLE", sv)
root.add_data_flow("BOTTLE", sv, "SINGXX", 0)
root.add_data_flow("BOTTLE", verses, "SINGXX", 1)
root.add_data_flow("SINGXX", 2, "BOTTLE", verses)
root.add_data_flow("BOTTLE", sv, "DECIMA", 0)
root.add_data_flow("DECIMA", 1, "BOTTLE", sv)
root.add_data_flow("DECIMA", 1, "COUNTX", 0)
root.add_data_flow("DECIMA", 1, "BOTTLE", 1)
root.add_data_flow("SINGXX", 2, "BOTTLE", 2)
sm = StateMachine(root)
run(sm)
result(sm)
show("executed", executed(sm))
show("rounds", core.global_variable_manager.get_variable("rounds"))
