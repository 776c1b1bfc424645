"""Changing transitions, data flows, ports and outcomes through their own objects' setters, and whole element
dicts through the container's setters: what RAFCON refuses (class names), what removing an element takes with
it, and the model after each refusal (nothing half-applied)."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_elements.transition import Transition
from rafcon.core.state_elements.data_flow import DataFlow

from _helpers import show, tree, try_call

root = HierarchyState("root", state_id="ROOTES")
a = ExecutionState("a", state_id="AAAAAA")
b = ExecutionState("b", state_id="BBBBBB")
a_out = a.add_output_data_port("o", "int", 1)
a_txt = a.add_output_data_port("t", "str", "x")
b_in = b.add_input_data_port("i", "int", 0)
a.add_outcome("other", 3)
root.add_state(a)
root.add_state(b)
root.set_start_state(a)
t1 = root.add_transition("AAAAAA", 0, "BBBBBB", None)
t2 = root.add_transition("BBBBBB", 0, "ROOTES", 0)
d1 = root.add_data_flow("AAAAAA", a_out, "BBBBBB", b_in)
t = root.transitions[t1]
d = root.data_flows[d1]

try_call("transition to unknown state", setattr, t, "to_state", "NOPEXX")
try_call("transition from unknown outcome", setattr, t, "from_outcome", 9)
try_call("transition to_outcome while to a state", setattr, t, "to_outcome", 0)
try_call("transition modify_origin unknown", t.modify_origin, "NOPEXX", 0)
try_call("transition modify_target to the parent outcome", t.modify_target, "ROOTES", 0)
show("transition now", t.from_state, t.from_outcome, t.to_state, t.to_outcome)
try_call("data flow to unknown key", setattr, d, "to_key", 42)
try_call("data flow from str port to int port", setattr, d, "from_key", a_txt)
try_call("data flow modify_target unknown state", d.modify_target, "NOPEXX", 0)
show("data flow now", d.from_state, d.from_key, d.to_state, d.to_key)
try_call("port data_type unknown", setattr, b.input_data_ports[b_in], "data_type", "no_such_type")
try_call("port name empty", setattr, b.input_data_ports[b_in], "name", "")
try_call("port default of other type", setattr, a.output_data_ports[a_out], "default_value", "text")
try_call("outcome name used", setattr, a.outcomes[3], "name", "success")
try_call("outcome name empty", setattr, a.outcomes[3], "name", "")
try_call("transitions setter with a non-dict", setattr, root, "transitions", [t])
try_call("transitions setter with a bad key", setattr, root, "data_flows", {99: d})
try_call("a detached transition added through the dict setter",
         setattr, root, "transitions", dict(root.transitions, **{}))
with_bad = dict(root.transitions)
with_bad[99] = Transition("NOPEXX", 0, "BBBBBB", None, 99)
try_call("transitions setter with one that does not fit", setattr, root, "transitions", with_bad)
try_call("data_flows setter with one that does not fit",
         setattr, root, "data_flows", {98: DataFlow("AAAAAA", a_txt, "BBBBBB", b_in, 98)})
show("-- after the refused edits")
tree(root)
try_call("remove outcome 3 (no transition)", a.remove_outcome, 3)
try_call("remove the outcome a transition starts at", a.remove_outcome, 0)
try_call("remove the output port a data flow starts at", a.remove_output_data_port, a_out)
show("-- after the removals")
tree(root)
try_call("data_flows setter with an empty dict", setattr, root, "data_flows", {})
show("data flows left", sorted(root.data_flows))
try_call("Transition with a non-int outcome", Transition, "AAAAAA", "x", "BBBBBB", None, 7)
try_call("DataFlow with a non-int key", DataFlow, "AAAAAA", "x", "BBBBBB", 0, 7)
