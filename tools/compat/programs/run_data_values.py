"""Data through a run: input defaults (also `$name` defaults read from global variables), values copied into
states (a state mutating its input leaves the sender's value alone), a value of another type passed on (RAFCON
only logs it), outputs a script does not set keep their defaults, keys that are no port."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import fmt, result, run, setup, show

setup()
core.global_variable_manager.set_variable("configured", 17)
root = HierarchyState("root", state_id="ROOTDV")
root.add_output_data_port("from_gvm", "int", 0)
root.add_output_data_port("list_after", "list", [])
root.add_output_data_port("typed", "int", 0)
root.add_output_data_port("untouched", "str", "default!")
root.add_scoped_variable("shared", "list", [1, 2])
a = ExecutionState("reads defaults", state_id="READER")
a.add_input_data_port("g", "int", "$configured")
a.add_input_data_port("plain", "int", 5)
a.add_input_data_port("lst", "list", [])
a.add_output_data_port("g", "int")
a.add_output_data_port("not int", "object")
a.add_output_data_port("keep", "str", "kept")
a.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    inputs['lst'].append('mutated')\n"
                 "    outputs['g'] = inputs['g'] + inputs['plain']\n"
                 "    outputs['not int'] = 'a string'\n"
                 "    outputs['no such port'] = 1\n"
                 "    return 0\n")
b = ExecutionState("sees", state_id="SEESXX")
b.add_input_data_port("lst", "list", [])
b.add_input_data_port("n", "int", 0)
b.add_input_data_port("keep", "str", "")
b.add_output_data_port("lst", "list")
b.add_output_data_port("n", "int")
b.add_output_data_port("keep", "str")
b.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    outputs['lst'] = inputs['lst']\n"
                 "    outputs['n'] = inputs['n']\n"
                 "    outputs['keep'] = inputs['keep']\n"
                 "    return 0\n")
root.add_state(a)
root.add_state(b)
root.set_start_state(a)
root.add_transition("READER", 0, "SEESXX", None)
root.add_transition("SEESXX", 0, "ROOTDV", 0)
root.add_data_flow("ROOTDV", 4, "READER", 2)
root.add_data_flow("ROOTDV", 4, "SEESXX", 0)
root.add_data_flow("READER", 3, "ROOTDV", 0)
root.add_data_flow("READER", 4, "SEESXX", 1)
root.add_data_flow("READER", 5, "SEESXX", 2)
root.add_data_flow("SEESXX", 3, "ROOTDV", 1)
root.add_data_flow("SEESXX", 4, "ROOTDV", 2)
sm = StateMachine(root)
run(sm)
result(sm)
show("reader inputs", fmt(dict(a.input_data)), "outputs", fmt(dict(a.output_data)))
show("sees inputs", fmt(dict(b.input_data)))
show("scoped variable default unchanged", fmt(root.scoped_variables[4].default_value))
