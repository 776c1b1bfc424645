"""A loaded machine edited through the API (a state added and wired in, a port, a scoped variable, a removed
transition), saved again: the files, then loaded and run."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

import rafcon.core.singleton as core
from _helpers import digest, executed, result, run, setup, show, tree

setup()
root = HierarchyState("root", state_id="ROOTEL")
a = ExecutionState("a", state_id="AAAAAA")
a.script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
root.add_state(a)
root.set_start_state(a)
root.add_transition("AAAAAA", 0, "ROOTEL", 0)
storage.save_state_machine_to_path(StateMachine(root), "m")
core.state_machine_manager.delete_all_state_machines()
sm = storage.load_state_machine_from_path("m")
r = sm.root_state
b = ExecutionState("b", state_id="BBBBBB")
b.add_input_data_port("v", "int", 0)
b.add_output_data_port("v", "int")
b.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['v'] = inputs['v'] + 1\n    return 0\n"
r.add_state(b)
t = [tid for tid, tr in r.transitions.items() if tr.from_state == "AAAAAA"][0]
r.remove_transition(t)
show("new transitions", r.add_transition("AAAAAA", 0, "BBBBBB", None), r.add_transition("BBBBBB", 0, "ROOTEL", 0))
sv = r.add_scoped_variable("v", "int", 41)
out = r.add_output_data_port("v", "int", 0)
r.add_data_flow("ROOTEL", sv, "BBBBBB", 0)
r.add_data_flow("BBBBBB", 1, "ROOTEL", out)
tree(r)
storage.save_state_machine_to_path(sm, "m")
digest("m")
core.state_machine_manager.delete_all_state_machines()
sm2 = storage.load_state_machine_from_path("m")
run(sm2)
result(sm2)
show("executed", executed(sm2))
