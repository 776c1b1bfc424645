"""Renaming states, ports and outcomes, descriptions, changing a port's type and default, start state by id."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import fmt, show, tree

root = HierarchyState("root", state_id="ROOTPR")
a = ExecutionState("a", state_id="AAAAAA")
b = ExecutionState("b", state_id="BBBBBB")
root.add_state(a)
root.add_state(b)
root.set_start_state("BBBBBB")
show("start", root.start_state_id)
root.start_state_id = "AAAAAA"
show("start", root.start_state_id)
a.name = "renamed"
a.description = "does things"
show("name", a.name, "description", a.description)
pid = a.add_input_data_port("speed", "int", 1)
port = a.input_data_ports[pid]
port.name = "velocity"
port.default_value = 5
show("port", port.name, port.data_type.__name__, fmt(port.default_value))
port.change_data_type("float", 2.5)
show("port", port.name, port.data_type.__name__, fmt(port.default_value))
port.data_type = "str"
show("port type str", port.data_type.__name__, fmt(port.default_value))
oid = a.add_outcome("done")
a.outcomes[oid].name = "finished"
show("outcomes", fmt({k: o.name for k, o in a.outcomes.items()}))
tree(root)
