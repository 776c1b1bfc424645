"""An execution state built through the API: default outcomes, added outcomes and ports, their ids and types."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort

from _helpers import fmt, show, tree

s = ExecutionState("Move arm", state_id="MOVEAR")
show("name", s.name, "id", s.state_id, "class", type(s).__name__)
show("outcome ids", sorted(s.outcomes))
show("add outcome 'reached' ->", s.add_outcome("reached"))
show("add outcome 'blocked' id 7 ->", s.add_outcome("blocked", 7))
show("add outcome 'later' ->", s.add_outcome("later"))
show("input speed ->", s.add_input_data_port("speed", "float", 0.5))
show("input target ->", s.add_input_data_port("target", "str", "home"))
show("input count ->", s.add_input_data_port("count", "int"))
show("input any ->", s.add_input_data_port("anything", "object", [1, 2]))
show("output reached_at ->", s.add_output_data_port("reached_at", "float", 1.0))
show("output log ->", s.add_output_data_port("log", "list"))
show("input with id 20 ->", s.add_input_data_port("extra", "bool", True, data_port_id=20))
port = s.input_data_ports[s.get_io_data_port_id_from_name_and_type("speed", InputDataPort)]
show("speed port:", type(port).__name__, port.name, port.data_type.__name__, fmt(port.default_value))
out = s.output_data_ports[s.get_io_data_port_id_from_name_and_type("log", OutputDataPort)]
show("log port:", type(out).__name__, out.name, out.data_type.__name__, fmt(out.default_value))
show("isinstance InputDataPort", isinstance(port, InputDataPort), "OutputDataPort", isinstance(out, OutputDataPort))
show("parent of port is state", port.parent is s)
show("data port ids", sorted(s.get_data_port_ids()))
tree(s)
show("is root", s.is_root_state, "parent", s.parent)
show("path", s.get_path())
