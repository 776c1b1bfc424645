"""A machine of every state type saved with storage.save_state_machine_to_path: the folder's files and a hash of
each (the files must be RAFCON's, byte for byte; only statemachine.json's time is masked)."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import digest, show

root = HierarchyState("Everything", state_id="ROOTEV")
root.add_input_data_port("start", "int", 2)
root.add_output_data_port("end", "float", 0.5)
root.add_scoped_variable("memo", "dict", {"k": [1, 2]})
root.add_outcome("failed")
e = ExecutionState("Compute", state_id="COMPUT")
e.add_input_data_port("x", "int", 1)
e.add_output_data_port("y", "float")
e.add_outcome("odd")
e.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['y'] = inputs['x'] / 2\n    return 0\n"
b = BarrierConcurrencyState("Both", state_id="BOTHXX")
b.add_state(ExecutionState("left", state_id="LEFTXX"))
b.add_state(ExecutionState("right", state_id="RIGHTX"))
b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BOTHXX", 0)
p = PreemptiveConcurrencyState("First wins", state_id="FIRSTW")
p.add_state(ExecutionState("quick", state_id="QUICKX"))
inner = HierarchyState("Inner", state_id="INNERX")
inner.add_state(ExecutionState("deep", state_id="DEEPXX"))
inner.set_start_state("DEEPXX")
inner.add_transition("DEEPXX", 0, "INNERX", 0)
p.add_state(inner)
p.add_transition("QUICKX", 0, "FIRSTW", 0)
for s in (e, b, p):
    root.add_state(s)
root.set_start_state("COMPUT")
root.add_transition("COMPUT", 0, "BOTHXX", None)
root.add_transition("COMPUT", 1, "ROOTEV", 1)
root.add_transition("BOTHXX", 0, "FIRSTW", None)
root.add_transition("FIRSTW", 0, "ROOTEV", 0)
root.add_data_flow("ROOTEV", 0, "COMPUT", 0)
root.add_data_flow("COMPUT", 1, "ROOTEV", 1)
sm = StateMachine(root)
storage.save_state_machine_to_path(sm, "saved_machine", delete_old_state_machine=True)
digest("saved_machine")
show("file_system_path is the folder:", sm.file_system_path.endswith("saved_machine"))
