"""A machine that is a single execution state: its inputs' defaults, its outputs, its final outcome; run twice
(the second run starts fresh)."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import history, result, run, setup, show

setup()
s = ExecutionState("alone", state_id="ALONEX")
s.add_input_data_port("base", "int", 10)
s.add_output_data_port("result", "int", -1)
s.add_output_data_port("untouched", "float", 0.5)
s.add_outcome("second")
s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    n = gvm.get_variable('n', default=0) + 1\n"
                 "    gvm.set_variable('n', n)\n"
                 "    outputs['result'] = inputs['base'] * n\n"
                 "    return 'second' if n > 1 else 'success'\n")
sm = StateMachine(s)
run(sm)
result(sm)
run(sm)
result(sm)
show("runs", core.global_variable_manager.get_variable("n"))
history(sm)
sm.clear_execution_histories()
show("after clear_execution_histories", len(sm.execution_histories))
