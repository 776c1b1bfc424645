"""Changing ports' types and defaults through the API as RAFCON does: the data_type setter (only the type
changes), change_data_type (int/float conversions, a default that no longer fits), default_value conversions
from strings, renames of ports, outcomes and scoped variables, and the errors for invalid values."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import fmt, show, tree, try_call

root = HierarchyState("root", state_id="ROOTPT")
s = ExecutionState("s", state_id="SSSSSS")
root.add_state(s)
pid = s.add_input_data_port("p", "float", 2.7)
port = s.input_data_ports[pid]


def state(label):
    show(label, port.data_type.__name__, fmt(port.default_value), type(port.default_value).__name__)


state("start")
port.change_data_type("int")
state("change_data_type int")
port.change_data_type("float")
state("change_data_type float")
port.change_data_type("str")
state("change_data_type str")
port.change_data_type("int", 5)
state("change_data_type int, 5")
port.data_type = "list"
state("data_type list")
port.data_type = "object"
state("data_type object")
port.default_value = "12"
state("default '12' for object")
port.data_type = "int"
port.default_value = "12"
state("default '12' for int")
try_call("default 'abc' for int", setattr, port, "default_value", "abc")
state("after")
try_call("default 1.5 for int", setattr, port, "default_value", 1.5)
try_call("unknown type", setattr, port, "data_type", "nonexistent_type_q")
state("after")
q = s.add_input_data_port("q", "float")
qp = s.input_data_ports[q]
show("q", qp.data_type.__name__, fmt(qp.default_value))
qp.change_data_type("int")
show("q int", qp.data_type.__name__, fmt(qp.default_value))
out = s.output_data_ports[s.add_output_data_port("r", "int", 3)]
out.change_data_type("float")
show("r", out.data_type.__name__, fmt(out.default_value))
out.name = "renamed_r"
sv = root.scoped_variables[root.add_scoped_variable("v", "bool", True)]
sv.name = "flag"
sv.data_type = "int"
show("scoped", sv.name, sv.data_type.__name__, fmt(sv.default_value))
sv.change_data_type("str", "yes")
show("scoped", sv.name, sv.data_type.__name__, fmt(sv.default_value))
o = s.outcomes[s.add_outcome("maybe")]
o.name = "perhaps"
try_call("outcome renamed to a taken name", setattr, o, "name", "success")
tree(root)
