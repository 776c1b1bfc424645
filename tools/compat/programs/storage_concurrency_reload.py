"""Barrier and preemptive states through save and load: the decider and its script, the children, then a run of
the loaded machine."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import history, result, run, setup, show, tree

setup()
root = HierarchyState("root", state_id="ROOTCR")
b = BarrierConcurrencyState("barrier", state_id="BARRIE")
for sid in ("BONEXX", "BTWOXX"):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
    b.add_state(s)
b.states[UNIQUE_DECIDER_STATE_ID].script_text = (
    "def execute(self, inputs, outputs, gvm):\n"
    "    gvm.set_variable('decided', sorted(self.get_outcome_for_state_name(n).name for n in ('bonexx', 'btwoxx')))\n"
    "    return 0\n")
b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
p = PreemptiveConcurrencyState("preemptive", state_id="PREEMP")
w = ExecutionState("winner", state_id="WINNER")
w.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    while not gvm.variable_exist('waiting'):\n        self.preemptive_wait(0.01)\n    return 0\n")
l = ExecutionState("loser", state_id="LOSERX")
l.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('waiting', True)\n    self.preemptive_wait()\n    return 0\n")
p.add_state(w)
p.add_state(l)
p.add_transition("WINNER", 0, "PREEMP", 0)
root.add_state(b)
root.add_state(p)
root.set_start_state(b)
root.add_transition("BARRIE", 0, "PREEMP", None)
root.add_transition("PREEMP", 0, "ROOTCR", 0)
built = tree(root, out=[])
storage.save_state_machine_to_path(StateMachine(root), "conc")
import rafcon.core.singleton as core
core.state_machine_manager.delete_all_state_machines()
sm = storage.load_state_machine_from_path("conc")
loaded = tree(sm.root_state, out=[])
show("alike", built == loaded)
if built != loaded:
    tree(sm.root_state)
run(sm)
result(sm)
show("decided", core.global_variable_manager.get_variable("decided"))
history(sm)
