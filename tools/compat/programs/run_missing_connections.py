"""Missing connections at run time: RAFCON waits for a missing start state or transition until one is added (the
program adds it while the run waits) or the run is stopped; an aborted outcome nobody handles goes up."""
import time

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import count_items, executed, outcome, run, setup, show, wait_for

setup()


def ex(sid, ret="0"):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.add_outcome("other")
    s.script_text = "def execute(self, inputs, outputs, gvm):\n    return %s\n" % ret
    return s


engine = core.state_machine_execution_engine
root = HierarchyState("no start", state_id="NOSTRT")
root.add_state(ex("CHILDX"))
root.add_transition("CHILDX", 0, "NOSTRT", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and count_items(sm.execution_histories[-1], "CallItem", "NOSTRT"),
         "the root to start")
time.sleep(0.3)
show("without start state: finished", engine.finished_or_stopped(), "root outcome", outcome(root))
root.set_start_state("CHILDX")
show("join ->", engine.join(30))
show("then:", outcome(root), executed(sm))
engine.stop()

root = HierarchyState("unhandled abort", state_id="UNHAND")
root.add_state(ex("ABORTS", "-1"))
root.set_start_state("ABORTS")
sm = StateMachine(root)
run(sm)
show("aborted outcome without transition:", outcome(root), executed(sm))

root = HierarchyState("stopped while waiting", state_id="STOPWT")
root.add_state(ex("LONELY"))
root.set_start_state("LONELY")
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and count_items(sm.execution_histories[-1], "ReturnItem", "STOPWT/LONELY"),
         "the state to finish")
time.sleep(0.3)
engine.stop()
show("join after stop ->", engine.join(30))
show("stopped while waiting for a transition:", outcome(root), executed(sm))

root = HierarchyState("waits for a transition", state_id="WAITTR")
first = ex("FIRSTX", "'other'")
root.add_state(first)
root.add_state(ex("SECOND"))
root.set_start_state("FIRSTX")
root.add_transition("SECOND", 0, "WAITTR", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and count_items(sm.execution_histories[-1], "ReturnItem", "WAITTR/FIRSTX"),
         "the first state to finish")
time.sleep(0.3)
show("while waiting: finished", engine.finished_or_stopped(), "root outcome", outcome(root))
root.add_transition("FIRSTX", 1, "SECOND", None)
show("join ->", engine.join(30))
show("then:", outcome(root), executed(sm))
engine.stop()
