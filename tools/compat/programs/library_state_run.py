"""Library states in a machine: constructor, library_path/library_name, state_copy, ports mirrored from the
library, runtime values (set_input_runtime_value, set_use_input_runtime_value), running them, a failing
library's error, saving the machine (the library is referenced, not copied) and loading it back."""
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

import rafcon.core.singleton as core
from _helpers import digest, executed, fmt, outcome, result, run, setup, show, tree
from _libraries import make_libraries

setup({"mylib": make_libraries()})
root = HierarchyState("uses libraries", state_id="ROOTLI")
root.add_output_data_port("sum", "int", 0)
root.add_output_data_port("count", "int", 0)
add = LibraryState("mylib", "adder", name="add", state_id="ADDLIB")
show("library", add.library_path, add.library_name, "copy", type(add.state_copy).__name__,
     add.state_copy.state_id, add.state_copy.name)
a = add.get_io_data_port_id_from_name_and_type("a", InputDataPort)
b = add.get_io_data_port_id_from_name_and_type("b", InputDataPort)
s = add.get_io_data_port_id_from_name_and_type("sum", OutputDataPort)
show("port ids", a, b, s, "outcomes", fmt({k: o.name for k, o in add.outcomes.items()}))
add.set_input_runtime_value(a, 40)
add.set_use_input_runtime_value(a, True)
add.set_input_runtime_value(b, 2)
add.set_use_input_runtime_value(b, False)
count = LibraryState("mylib/tools", "counter", name="count", state_id="CNTLIB")
n = count.get_io_data_port_id_from_name_and_type("n", InputDataPort)
count.input_data_port_runtime_values[n] = 5
count.use_runtime_value_input_data_ports[n] = True
for st in (add, count):
    root.add_state(st)
root.set_start_state(add)
root.add_transition("ADDLIB", 0, "CNTLIB", None)
root.add_transition("ADDLIB", 1, "ROOTLI", -1)
root.add_transition("CNTLIB", 0, "ROOTLI", 0)
root.add_data_flow("ADDLIB", s, "ROOTLI", 0)
root.add_data_flow("CNTLIB", count.get_io_data_port_id_from_name_and_type("count", OutputDataPort), "ROOTLI", 1)
tree(root)
sm = StateMachine(root)
run(sm)
result(sm)
show("executed", executed(sm))
show("library outcomes", outcome(add), outcome(count), "copy outcome", outcome(add.state_copy))
storage.save_state_machine_to_path(sm, "with_libs")
digest("with_libs")
loaded = storage.load_state_machine_from_path("with_libs")
show("loaded alike", tree(loaded.root_state, out=[]) == tree(root, out=[]))
core.state_machine_manager.remove_state_machine(sm.state_machine_id)  # it is open from the same folder
run(loaded)
result(loaded)

show("-- a failing library")
fr = HierarchyState("failing root", state_id="ROOTFA")
fl = LibraryState("mylib/tools", "failing", name="fails", state_id="FAILST")
fr.add_state(fl)
fr.set_start_state(fl)
fr.add_transition("FAILST", 0, "ROOTFA", 0)
sm2 = StateMachine(fr)
run(sm2)
show("outcome", outcome(fr), "library outcome", outcome(fl), "error", type(fr.output_data.get("error")).__name__)
