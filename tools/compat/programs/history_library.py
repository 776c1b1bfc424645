"""History items of a library state and its content: paths through the library, to_dict's library fields."""
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_machine import StateMachine

from _helpers import history, run, setup, show
from _libraries import make_libraries

setup({"mylib": make_libraries()})
root = HierarchyState("root", state_id="ROOTHL")
lib = LibraryState("mylib/tools", "counter", name="my counter", state_id="LIBCNT")
lib.input_data_port_runtime_values[0] = 2
lib.use_runtime_value_input_data_ports[0] = True
root.add_state(lib)
root.set_start_state(lib)
root.add_transition("LIBCNT", 0, "ROOTHL", 0)
sm = StateMachine(root)
run(sm)
history(sm)
for item in sm.execution_histories[0]:
    d = item.to_dict(pickled=False)
    show(d["item_type"], d["path"], d["path_by_name"], d["state_type"], d["is_library"], d["library_name"],
         d["library_path"], d["library_state_name"], d["state_name"])
