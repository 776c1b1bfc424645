"""History items of a library state run twice in a loop: the scoped data and input/output data of the items
of the library state and of its content (the library's own scoped variable), by path, per run."""
import json

from rafcon.core.execution.execution_history_items import CallItem, ReturnItem
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_machine import StateMachine

from _helpers import fmt, result, run, setup, show
from _libraries import make_libraries

setup({"mylib": make_libraries()})
root = HierarchyState("root", state_id="ROOTLS")
root.add_scoped_variable("rounds", "int", 0)
root.add_output_data_port("count", "int", 0)
lib = LibraryState("mylib/tools", "counter", name="my counter", state_id="LIBCNT")
lib.input_data_port_runtime_values[0] = 2
lib.use_runtime_value_input_data_ports[0] = True
again = ExecutionState("again", state_id="AGAINX")
again.add_input_data_port("rounds", "int", 0)
again.add_output_data_port("rounds", "int", 0)
again.add_outcome("more")
again.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['rounds'] = inputs['rounds'] + 1\n"
                     "    return 'more' if outputs['rounds'] < 2 else 0\n")
root.add_state(lib)
root.add_state(again)
root.set_start_state(lib)
root.add_transition("LIBCNT", 0, "AGAINX", None)
root.add_transition("AGAINX", 1, "LIBCNT", None)
root.add_transition("AGAINX", 0, "ROOTLS", 0)
root.add_data_flow("ROOTLS", 0, "AGAINX", 0)
root.add_data_flow("AGAINX", 1, "ROOTLS", 0)
root.add_data_flow("LIBCNT", 1, "ROOTLS", 1)
sm = StateMachine(root)
run(sm)
result(sm)
for item in sm.execution_histories[0]:
    if not isinstance(item, (CallItem, ReturnItem)):
        show(type(item).__name__)
        continue
    d = item.to_dict(pickled=False)
    show(type(item).__name__, item.path, d["path_by_name"], item.call_type.name, d["is_library"],
         "scoped", fmt({k: (v.name, v.value) for k, v in item.scoped_data.items()}),
         "io", fmt({k: json.loads(v) for k, v in d["input_output_data"].items()}))
