"""A preemptive concurrency state: the first branch to finish wins, the others are preempted (preemptive_wait
returns True), a preempted hierarchy's preemption handler runs behind its -2 outcome. The winner waits until
the others wait: RAFCON misses the preemption of a state that starts after it."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import fmt, outcome, result, run, setup, show

setup()
root = HierarchyState("root", state_id="ROOTPE")
root.add_output_data_port("winner", "str", "")
p = PreemptiveConcurrencyState("Race", state_id="RACEXX")
p.add_output_data_port("winner", "str", "")
fast = ExecutionState("fast", state_id="FASTXX")
fast.add_output_data_port("winner", "str")
fast.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    while not (gvm.variable_exist('slow_waiting') and gvm.variable_exist('waiter_waiting')):\n"
                    "        self.preemptive_wait(0.01)\n"
                    "    outputs['winner'] = self.name\n"
                    "    return 0\n")
slow = ExecutionState("slow", state_id="SLOWXX")
slow.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    gvm.set_variable('slow_waiting', True)\n"
                    "    preempted = self.preemptive_wait(30)\n"
                    "    gvm.set_variable('slow_preempted', preempted)\n"
                    "    gvm.set_variable('slow_flag', self.preempted)\n"
                    "    return 0\n")
guarded = HierarchyState("guarded", state_id="GUARDX")
waiter = ExecutionState("waiter", state_id="WAITER")
waiter.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                      "    gvm.set_variable('waiter_waiting', True)\n"
                      "    self.preemptive_wait()\n"
                      "    return 0\n")
cleanup = ExecutionState("cleanup", state_id="CLEANU")
cleanup.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                       "    gvm.set_variable('cleanup_ran', True)\n"
                       "    return 0\n")
guarded.add_state(waiter)
guarded.add_state(cleanup)
guarded.set_start_state(waiter)
guarded.add_transition("WAITER", -2, "CLEANU", None)
guarded.add_transition("WAITER", 0, "GUARDX", 0)
guarded.add_transition("CLEANU", 0, "GUARDX", -2)
for s in (fast, slow, guarded):
    p.add_state(s)
p.add_transition("FASTXX", 0, "RACEXX", 0)
p.add_data_flow("FASTXX", 0, "RACEXX", 0)
root.add_state(p)
root.set_start_state(p)
root.add_transition("RACEXX", 0, "ROOTPE", 0)
root.add_data_flow("RACEXX", 0, "ROOTPE", 0)
sm = StateMachine(root)
run(sm)
result(sm)
gvm = core.global_variable_manager
show("gvm", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
for s in (p, fast, slow, guarded, waiter, cleanup):
    show(s.name, "outcome", outcome(s))
