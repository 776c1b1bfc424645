"""The engine's status.execution_mode and finished_or_stopped() before, during and after a run, and
StateMachineExecutionStatus's members."""
from rafcon.core.execution.execution_status import StateMachineExecutionStatus
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.state import StateExecutionStatus
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
show("members", [m.name for m in StateMachineExecutionStatus])
show("before: mode", engine.status.execution_mode, "finished_or_stopped", engine.finished_or_stopped())
root = HierarchyState("root", state_id="ROOTST")
a = ExecutionState("a", state_id="AAAAAA")
a.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    gvm.set_variable('a_running', True)\n"
                 "    while not gvm.variable_exist('go'):\n"
                 "        self.preemptive_wait(0.01)\n"
                 "    return 0\n")
root.add_state(a)
root.set_start_state(a)
root.add_transition("AAAAAA", 0, "ROOTST", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.variable_exist("a_running"), "a to run")
show("during: mode", engine.status.execution_mode, "finished_or_stopped", engine.finished_or_stopped())
show("during: root status", root.state_execution_status, "a status", a.state_execution_status)
show("during: active machine is ours", core.state_machine_manager.active_state_machine_id == sm.state_machine_id)
gvm.set_variable("go", True)
show("join ->", engine.join(30))
show("after: mode", engine.status.execution_mode is StateMachineExecutionStatus.FINISHED,
     "finished_or_stopped", engine.finished_or_stopped())
show("after: root", outcome(root), root.state_execution_status is StateExecutionStatus.INACTIVE)
show("after: active machine id", core.state_machine_manager.active_state_machine_id)
engine.stop()
show("after stop: mode", engine.status.execution_mode, "finished_or_stopped", engine.finished_or_stopped())
