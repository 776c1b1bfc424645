"""Save, load, compare: the loaded tree equals the built one, saving the loaded machine gives the same files, and
a loaded machine runs."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import digest, result, run, setup, show, tree

setup()
root = HierarchyState("Round trip", state_id="ROUNDT")
root.add_input_data_port("n", "int", 4)
root.add_output_data_port("out", "list", [])
root.add_scoped_variable("acc", "list", [])
step = ExecutionState("Append", state_id="APPEND")
step.add_input_data_port("acc", "list", [])
step.add_input_data_port("n", "int", 0)
step.add_output_data_port("acc", "list")
step.add_outcome("again")
step.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    acc = inputs['acc'] + [len(inputs['acc'])]\n"
                    "    outputs['acc'] = acc\n"
                    "    return 'again' if len(acc) < inputs['n'] else 'success'\n")
root.add_state(step)
root.set_start_state(step)
root.add_transition("APPEND", 1, "APPEND", None)
root.add_transition("APPEND", 0, "ROUNDT", 0)
root.add_data_flow("ROUNDT", 2, "APPEND", 0)
root.add_data_flow("ROUNDT", 0, "APPEND", 1)
root.add_data_flow("APPEND", 2, "ROUNDT", 2)
root.add_data_flow("APPEND", 2, "ROUNDT", 1)
built = tree(root, out=[])
storage.save_state_machine_to_path(StateMachine(root), "first", delete_old_state_machine=True)
sm = storage.load_state_machine_from_path("first")
show("loaded", type(sm).__name__, "root", type(sm.root_state).__name__, sm.root_state.state_id)
loaded = tree(sm.root_state, out=[])
show("tree alike:", built == loaded)
if built != loaded:
    tree(sm.root_state)
storage.save_state_machine_to_path(sm, "second", delete_old_state_machine=True)
digest("first")
show("-- saved again")
digest("second")
run(sm)
result(sm)
