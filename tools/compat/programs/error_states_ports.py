"""Bad states, ports, outcomes and scoped variables: wrong types, duplicates, unknown ids. Class names printed, the
model printed after the failed calls."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_elements.data_port import InputDataPort

from _helpers import show, tree, try_call

root = HierarchyState("root", state_id="ROOTSP")
a = ExecutionState("a", state_id="AAAAAA")
a.add_input_data_port("i", "int", 0)
root.add_state(a)
try_call("state name not a str", ExecutionState, 42)
try_call("state id not a str", ExecutionState, "x", state_id=7)
try_call("add_state of a non-state", root.add_state, "AAAAAA")
again = ExecutionState("again", state_id="AAAAAA")
new_id = try_call("add_state with a used id (RAFCON gives it a new random id)",
                  lambda: root.add_state(again) == "AAAAAA")
show("the state's id changed:", again.state_id != "AAAAAA", "both there:", len(root.states))
root.remove_state(again.state_id)
try_call("remove unknown state", root.remove_state, "NOPEXX")
try_call("set_start_state unknown", root.set_start_state, "NOPEXX")
try_call("input port name used", a.add_input_data_port, "i", "int")
try_call("input port unknown type", a.add_input_data_port, "j", "no_such_type")
try_call("input port default of other type", a.add_input_data_port, "k", "int", "text")
try_call("output port name not str", a.add_output_data_port, 3, "int")
try_call("port id used", a.add_output_data_port, "o", "int", data_port_id=0)
try_call("remove unknown input", a.remove_input_data_port, 99)
try_call("remove unknown output", a.remove_output_data_port, 99)
try_call("outcome name used", a.add_outcome, "success")
try_call("outcome id used", a.add_outcome, "other", 0)
try_call("remove unknown outcome", a.remove_outcome, 5)
try_call("remove aborted outcome", a.remove_outcome, -1)
try_call("remove preempted outcome", a.remove_outcome, -2)
root.add_scoped_variable("s", "int", 1)
try_call("scoped variable name used", root.add_scoped_variable, "s", "int")
try_call("scoped variable unknown type", root.add_scoped_variable, "t", "no_such_type")
try_call("remove unknown scoped variable", root.remove_scoped_variable, 99)
try_call("get_scoped_variable_from_name unknown", root.get_scoped_variable_from_name, "nope")
try_call("port id from unknown name", a.get_io_data_port_id_from_name_and_type, "nope", InputDataPort)
try_call("rename to empty", setattr, a, "name", "")
try_call("rename to non-str", setattr, a, "name", None)
try_call("script_text non-str", setattr, a, "script_text", 5)
show("-- model after the failed calls")
tree(root)
