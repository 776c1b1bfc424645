"""ConcurrencyItem: one history per branch of a barrier and of a preemptive state, preempted branches
included."""
from rafcon.core.execution.execution_history_items import ConcurrencyItem
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

from _helpers import history, result, run, setup, show


def ex(sid, body="    return 0\n"):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + body
    return s


setup()
root = HierarchyState("root", state_id="ROOTCO")
b = BarrierConcurrencyState("barrier", state_id="BARRIE")
branch = HierarchyState("branch", state_id="BRANCH")
branch.add_state(ex("INNERA"))
branch.add_state(ex("INNERB"))
branch.set_start_state("INNERA")
branch.add_transition("INNERA", 0, "INNERB", None)
branch.add_transition("INNERB", 0, "BRANCH", 0)
b.add_state(ex("SIMPLE"))
b.add_state(branch)
b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
p = PreemptiveConcurrencyState("preemptive", state_id="PREEMP")
p.add_state(ex("WINNER", "    while not gvm.variable_exist('loser_waits'):\n        self.preemptive_wait(0.01)\n"
                         "    return 0\n"))
p.add_state(ex("LOSERX", "    gvm.set_variable('loser_waits', True)\n    self.preemptive_wait()\n    return 0\n"))
p.add_transition("WINNER", 0, "PREEMP", 0)
root.add_state(b)
root.add_state(p)
root.set_start_state(b)
root.add_transition("BARRIE", 0, "PREEMP", None)
root.add_transition("PREEMP", 0, "ROOTCO", 0)
sm = StateMachine(root)
run(sm)
result(sm)
history(sm)
items = [i for i in sm.execution_histories[0] if isinstance(i, ConcurrencyItem)]
for item in items:
    show(item.path, "branches", len(item.execution_histories),
         "first items linked to the ConcurrencyItem", [len(hh) == 0 or hh[0].prev is item for hh in item.execution_histories])
    show("to_dict", item.to_dict(pickled=False)["item_type"], item.to_dict(pickled=False)["call_type"])
