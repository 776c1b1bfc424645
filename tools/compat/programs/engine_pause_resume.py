"""Pause: the running state is told (self.paused), no transition is taken while paused; start() resumes."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import time
import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
root = HierarchyState("root", state_id="ROOTPA")
a = ExecutionState("a", state_id="AAAAAA")
a.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('a_running', True)\n"
                 "    while not gvm.variable_exist('go'):\n"
                 "        self.wait_for_interruption(0.01)\n"
                 "        if self.paused:\n"
                 "            gvm.set_variable('a_saw_pause', True)\n"
                 "    return 0\n")
b = ExecutionState("b", state_id="BBBBBB")
b.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('b_ran', True)\n"
                 "    return 0\n")
root.add_state(a)
root.add_state(b)
root.set_start_state(a)
root.add_transition("AAAAAA", 0, "BBBBBB", None)
root.add_transition("BBBBBB", 0, "ROOTPA", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.variable_exist("a_running"), "a to run")
engine.pause()
show("mode after pause", engine.status.execution_mode, "finished_or_stopped", engine.finished_or_stopped())
wait_for(lambda: gvm.variable_exist("a_saw_pause"), "a to see the pause")
gvm.set_variable("go", True)
wait_for(lambda: a.final_outcome is not None, "a to finish")
time.sleep(0.3)  # were the pause ignored, b would run now
show("a finished:", outcome(a), "b ran while paused:", gvm.variable_exist("b_ran"))
engine.start()
show("mode after resume", engine.status.execution_mode)
show("join ->", engine.join(30))
show("b ran:", gvm.variable_exist("b_ran"), "root", outcome(root))
show("executed", executed(sm))
show("gvm", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
engine.stop()
