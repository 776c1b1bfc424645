"""The engine called at odd moments: stop and join when nothing runs, start while a machine runs (RAFCON resumes
it), a second machine started while one runs, pause then stop, a start state path that names no state, and
execute_state_machine_from_path of a folder that does not exist; the exception classes and the mode after."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, outcome, setup, show, try_call, wait_for

setup()
gvm = core.global_variable_manager
engine = core.state_machine_execution_engine


def mode():
    return engine.status.execution_mode.name


def waiting_machine(sid):
    root = HierarchyState("root " + sid, state_id=sid)
    w = ExecutionState("w", state_id="W" + sid[1:])
    w.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('%s waits', True)\n"
                     "    self.preemptive_wait()\n"
                     "    return 0\n" % sid)
    root.add_state(w)
    root.set_start_state(w)
    root.add_transition(w.state_id, 0, sid, 0)
    sm = StateMachine(root)
    core.state_machine_manager.add_state_machine(sm)
    return sm


try_call("stop when nothing runs", engine.stop)
show("mode", mode(), "finished_or_stopped", engine.finished_or_stopped())
sm1 = waiting_machine("MACHN1")
sm2 = waiting_machine("MACHN2")
engine.start(sm1.state_machine_id)
wait_for(lambda: gvm.get_variable("MACHN1 waits", default=False), "machine 1 to wait")
try_call("start again while running", engine.start, sm1.state_machine_id)
show("mode", mode())
try_call("start another machine while one runs", engine.start, sm2.state_machine_id)
show("mode", mode(), "active", core.state_machine_manager.active_state_machine_id == sm1.state_machine_id)
try_call("pause", engine.pause)
show("mode", mode())
try_call("stop while paused", engine.stop)
show("join", engine.join(30), "mode", mode(), "root", outcome(sm1.root_state))
show("machine 2 ran", gvm.get_variable("MACHN2 waits", default=False), executed(sm2) if sm2.execution_histories else [])
try_call("join after the end", engine.join, 1)
gvm.delete_variable("MACHN1 waits")
try_call("start with a start state path that names no state", engine.start, sm1.state_machine_id, "MACHN1/NOPEXX")
wait_for(lambda: engine.finished_or_stopped() or gvm.get_variable("MACHN1 waits", default=False), "the start")
engine.stop()
engine.join(30)
show("after the bad path: root", outcome(sm1.root_state), "mode", mode())
try_call("execute_state_machine_from_path of no folder", engine.execute_state_machine_from_path,
         path=os.path.join(os.getcwd(), "no_such_machine"))
show("mode", mode())
