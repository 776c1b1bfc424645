"""Library machines the library programs mount: under ./libs, `adder` (an execution state: a + b, outcome
`negative` below zero), `tools/counter` (a hierarchy counting to its input `n`) and `tools/failing` (raises)."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage


def make_libraries(folder="libs"):
    adder = ExecutionState("Adder", state_id="ADDERL")
    adder.add_input_data_port("a", "int", 1)
    adder.add_input_data_port("b", "int", 2)
    adder.add_output_data_port("sum", "int", 0)
    adder.add_outcome("negative")
    adder.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                         "    outputs['sum'] = inputs['a'] + inputs['b']\n"
                         "    return 'negative' if outputs['sum'] < 0 else 0\n")
    storage.save_state_machine_to_path(StateMachine(adder), os.path.join(folder, "adder"))

    counter = HierarchyState("Counter", state_id="COUNTL")
    counter.add_input_data_port("n", "int", 3)
    counter.add_output_data_port("count", "int", 0)
    counter.add_scoped_variable("i", "int", 0)
    inc = ExecutionState("inc", state_id="INCREM")
    inc.add_input_data_port("i", "int", 0)
    inc.add_input_data_port("n", "int", 0)
    inc.add_output_data_port("i", "int", 0)
    inc.add_outcome("again")
    inc.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                       "    outputs['i'] = inputs['i'] + 1\n"
                       "    return 'again' if outputs['i'] < inputs['n'] else 0\n")
    counter.add_state(inc)
    counter.set_start_state(inc)
    counter.add_transition("INCREM", 1, "INCREM", None)
    counter.add_transition("INCREM", 0, "COUNTL", 0)
    counter.add_data_flow("COUNTL", 2, "INCREM", 0)
    counter.add_data_flow("COUNTL", 0, "INCREM", 1)
    counter.add_data_flow("INCREM", 2, "COUNTL", 2)
    counter.add_data_flow("INCREM", 2, "COUNTL", 1)
    storage.save_state_machine_to_path(StateMachine(counter), os.path.join(folder, "tools", "counter"))

    failing = ExecutionState("Failing", state_id="FAILLB")
    failing.script_text = "def execute(self, inputs, outputs, gvm):\n    raise KeyError('library failure')\n"
    storage.save_state_machine_to_path(StateMachine(failing), os.path.join(folder, "tools", "failing"))
    return os.path.abspath(folder)


def rel(path):
    """A path the library manager returns, relative to the working directory (it is absolute in RAFCON)."""
    return None if path is None else os.path.relpath(path)
