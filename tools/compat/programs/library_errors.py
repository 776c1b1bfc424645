"""Library states cannot be edited inside; unknown libraries; bad runtime values (class names, model after)."""
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState

from _helpers import setup, tree, try_call
from _libraries import make_libraries

setup({"mylib": make_libraries()})
lib = LibraryState("mylib", "adder", name="add", state_id="ADDLIB")
try_call("add_outcome", lib.add_outcome, "extra")
try_call("add_input_data_port", lib.add_input_data_port, "c", "int")
try_call("add_output_data_port", lib.add_output_data_port, "d", "int")
try_call("remove_outcome", lib.remove_outcome, 1)
try_call("runtime value of wrong type", lib.set_input_runtime_value, 0, "text")
try_call("runtime value of unknown port", lib.set_input_runtime_value, 99, 1)
try_call("unknown library", LibraryState, "mylib", "nope", name="x", state_id="XXXXXX", allow_user_interaction=False)
try_call("unknown library root", LibraryState, "nolib", "adder", name="y", state_id="YYYYYY",
         allow_user_interaction=False)
tree(lib)
h = HierarchyState("h", state_id="HHHHHH")
h.add_state(lib)
try_call("transition from unknown library outcome", h.add_transition, "ADDLIB", 7, "HHHHHH", 0)
tree(h)
