"""The engine and manager asked the impossible: join before any start, start of an unknown machine id, an
unknown active machine; the exception class, and the engine's mode after."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import result, run, setup, show, try_call

setup()
engine = core.state_machine_execution_engine
try_call("join before start", engine.join, 0.2)
try_call("start unknown machine", engine.start, 99)
show("mode", engine.status.execution_mode.name, "finished_or_stopped", engine.finished_or_stopped())
engine.stop()
try_call("set an unknown active machine id", setattr, core.state_machine_manager, "active_state_machine_id", 42)
show("active", core.state_machine_manager.active_state_machine_id)
try_call("set a non-int active machine id", setattr, core.state_machine_manager, "active_state_machine_id", "x")
show("active", core.state_machine_manager.active_state_machine_id)
core.state_machine_manager.active_state_machine_id = None
s = ExecutionState("fine", state_id="FINEXX")
s.script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
sm = StateMachine(s)
run(sm)
result(sm)
show("mode after a good run", engine.status.execution_mode.name)
