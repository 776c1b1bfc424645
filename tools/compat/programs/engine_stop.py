"""Stop: running states are preempted, the root leaves on `preempted`, the mode is STOPPED; the preempted state's
preemptive_wait returns True; a later start runs the machine again from the beginning."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
root = HierarchyState("root", state_id="ROOTSO")
inner = HierarchyState("inner", state_id="INNERX")
a = ExecutionState("a", state_id="AAAAAA")
a.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('runs', gvm.get_variable('runs', default=0) + 1)\n"
                 "    if gvm.get_variable('runs') > 1:\n"
                 "        return 0\n"
                 "    gvm.set_variable('a_running', True)\n"
                 "    gvm.set_variable('wait_result', self.preemptive_wait())\n"
                 "    return 0\n")
b = ExecutionState("b", state_id="BBBBBB")
b.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('b_ran', True)\n"
                 "    return 0\n")
inner.add_state(a)
inner.set_start_state(a)
inner.add_transition("AAAAAA", 0, "INNERX", 0)
root.add_state(inner)
root.add_state(b)
root.set_start_state(inner)
root.add_transition("INNERX", 0, "BBBBBB", None)
root.add_transition("BBBBBB", 0, "ROOTSO", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.variable_exist("a_running"), "a to run")
engine.stop()
show("join after stop ->", engine.join(30))
show("mode", engine.status.execution_mode, "finished_or_stopped", engine.finished_or_stopped())
for s in (root, inner, a):
    show(s.name, "outcome", outcome(s))
show("gvm", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
show("executed", executed(sm))
show("-- start again")
engine.start(sm.state_machine_id)
show("join ->", engine.join(30))
show("root", outcome(root), "b ran", gvm.variable_exist("b_ran"), "histories", len(sm.execution_histories))
show("executed", executed(sm))
engine.stop()
