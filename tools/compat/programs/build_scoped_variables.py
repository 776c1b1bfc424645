"""Scoped variables: add, find by name, ids shared with the ports' id space, remove (and the data flows with it)."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_elements.scope import ScopedVariable

from _helpers import fmt, show, tree

h = HierarchyState("Counter", state_id="COUNTR")
show("input n ->", h.add_input_data_port("n", "int", 3))
show("scoped counter ->", h.add_scoped_variable("counter", "int", 0))
show("scoped names ->", h.add_scoped_variable("names", "list", ["a"]))
show("scoped with id 9 ->", h.add_scoped_variable("flag", "bool", False, scoped_variable_id=9))
show("output total ->", h.add_output_data_port("total", "int"))
sv_id = h.get_scoped_variable_from_name("names")
show("get_scoped_variable_from_name('names') ->", sv_id)
sv = h.scoped_variables[sv_id]
show("scoped variable", type(sv).__name__, isinstance(sv, ScopedVariable), sv.name, sv.data_type.__name__,
     fmt(sv.default_value))
e = ExecutionState("inc", state_id="INCXXX")
e.add_input_data_port("c", "int")
e.add_output_data_port("c", "int")
h.add_state(e)
show("df scoped->child", h.add_data_flow("COUNTR", 1, "INCXXX", 0))
show("df child->scoped", h.add_data_flow("INCXXX", 1, "COUNTR", 1))
show("df input->scoped", h.add_data_flow("COUNTR", 0, "COUNTR", 1))
show("df scoped->output", h.add_data_flow("COUNTR", 1, "COUNTR", 3))
tree(h)
h.remove_scoped_variable(1)
show("after removing 'counter':")
tree(h)
show("data port ids", sorted(h.get_data_port_ids()))
