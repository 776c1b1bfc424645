"""What barrier and preemptive states refuse: removing or replacing the decider, transitions between concurrent
children, start states."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, DeciderState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.states.execution_state import ExecutionState

from _helpers import show, tree, try_call

b = BarrierConcurrencyState("b", state_id="BARRIE")
b.add_state(ExecutionState("one", state_id="ONEXXX"))
b.add_state(ExecutionState("two", state_id="TWOXXX"))
try_call("remove decider", b.remove_state, UNIQUE_DECIDER_STATE_ID)
try_call("add second decider", b.add_state, DeciderState("d2", state_id="DECID2"))
try_call("transition between children", b.add_transition, "ONEXXX", -1, "TWOXXX", None)
try_call("child outcome to barrier outcome", b.add_transition, "ONEXXX", -1, "BARRIE", 0)
try_call("set start state", b.set_start_state, "ONEXXX")
show("-- barrier after")
tree(b)
p = PreemptiveConcurrencyState("p", state_id="PREEMP")
p.add_state(ExecutionState("one", state_id="ONEXXX"))
p.add_state(ExecutionState("two", state_id="TWOXXX"))
try_call("transition between children", p.add_transition, "ONEXXX", 0, "TWOXXX", None)
try_call("child to preemptive outcome", p.add_transition, "ONEXXX", 0, "PREEMP", 0)
try_call("set start state", p.set_start_state, "ONEXXX")
show("-- preemptive after")
tree(p)
