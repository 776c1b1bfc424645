"""Barrier and preemptive concurrency states: the decider, UNIQUE_DECIDER_STATE_ID, DeciderState, children."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, DeciderState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.states.concurrency_state import ConcurrencyState
from rafcon.core.states.container_state import ContainerState
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState

from _helpers import show, tree

show("UNIQUE_DECIDER_STATE_ID", UNIQUE_DECIDER_STATE_ID)
b = BarrierConcurrencyState("Barrier", state_id="BARRIE")
decider = b.states[UNIQUE_DECIDER_STATE_ID]
show("decider", type(decider).__name__, decider.name, isinstance(decider, DeciderState),
     isinstance(decider, ExecutionState))
for sid in ("LEFTAR", "RIGHTA"):
    show("add", sid, b.add_state(ExecutionState("arm " + sid, state_id=sid)))
show("transitions after adding", sorted((t.from_state, t.from_outcome, t.to_state, t.to_outcome)
                                        for t in b.transitions.values()))
show("decider -> barrier.success", b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0))
tree(b)
p = PreemptiveConcurrencyState("Race", state_id="RACEPP")
p.add_state(ExecutionState("fast", state_id="FASTXX"))
p.add_state(HierarchyState("slow", state_id="SLOWXX"))
show("p transitions", len(p.transitions))
show("t fast -> race.success", p.add_transition("FASTXX", 0, "RACEPP", 0))
tree(p)
for st in (b, p, decider):
    show(type(st).__name__, "ContainerState", isinstance(st, ContainerState), "ConcurrencyState",
         isinstance(st, ConcurrencyState))
d = DeciderState("my decider")
show("DeciderState() id", d.state_id)
