"""Concurrency nested in concurrency: a preemptive state whose winner is a barrier with a hierarchy branch, loser
branches preempted while waiting; the outputs through all levels and the history shape."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

from _helpers import history, outcome, result, run, setup, show


def ex(sid, body, out=None):
    s = ExecutionState(sid.lower(), state_id=sid)
    if out:
        s.add_output_data_port(out, "int", 0)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + body
    return s


setup()
root = HierarchyState("root", state_id="ROOTNC")
root.add_output_data_port("n", "int", 0)
race = PreemptiveConcurrencyState("race", state_id="RACEXX")
race.add_output_data_port("n", "int", 0)
both = BarrierConcurrencyState("both", state_id="BOTHXX")
both.add_output_data_port("n", "int", 0)
left = ex("LEFTXX", "    while not gvm.variable_exist('waiting'):\n        self.preemptive_wait(0.01)\n"
                    "    outputs['n'] = 20\n    return 0\n", "n")
seq = HierarchyState("seq", state_id="SEQXXX")
seq.add_output_data_port("n", "int", 0)
one = ex("ONEXXX", "    outputs['n'] = 1\n    return 0\n", "n")
two = ex("TWOXXX", "    outputs['n'] = 2\n    return 0\n", "n")
seq.add_state(one)
seq.add_state(two)
seq.set_start_state(one)
seq.add_transition("ONEXXX", 0, "TWOXXX", None)
seq.add_transition("TWOXXX", 0, "SEQXXX", 0)
seq.add_data_flow("TWOXXX", 0, "SEQXXX", 0)
both.add_state(left)
both.add_state(seq)
decider = both.states[UNIQUE_DECIDER_STATE_ID]
dl = decider.add_input_data_port("l", "int", 0)
ds = decider.add_input_data_port("s", "int", 0)
dn = decider.add_output_data_port("n", "int", 0)
decider.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['n'] = inputs['l'] + inputs['s']\n    return 0\n"
both.add_data_flow("LEFTXX", 0, UNIQUE_DECIDER_STATE_ID, dl)
both.add_data_flow("SEQXXX", 0, UNIQUE_DECIDER_STATE_ID, ds)
both.add_data_flow(UNIQUE_DECIDER_STATE_ID, dn, "BOTHXX", 0)
both.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BOTHXX", 0)
loser = ex("LOSERX", "    gvm.set_variable('waiting', True)\n    self.preemptive_wait()\n    return 0\n")
race.add_state(both)
race.add_state(loser)
race.add_transition("BOTHXX", 0, "RACEXX", 0)
race.add_data_flow("BOTHXX", 0, "RACEXX", 0)
root.add_state(race)
root.set_start_state(race)
root.add_transition("RACEXX", 0, "ROOTNC", 0)
root.add_data_flow("RACEXX", 0, "ROOTNC", 0)
sm = StateMachine(root)
run(sm)
result(sm)
for s in (race, both, left, seq, loser):
    show(s.name, outcome(s))
history(sm)
