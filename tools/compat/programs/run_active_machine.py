"""start() without an id runs the active machine; with two machines registered the chosen one runs; the machine's
own join(); sm.start() is not the way (engine.start is)."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import outcome, setup, show

setup()
engine = core.state_machine_execution_engine
sms = []
for sid in ("FIRSTM", "SECOND"):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('ran', gvm.get_variable('ran', default=[]) + [self.name])\n"
                     "    return 0\n")
    sm = StateMachine(s)
    core.state_machine_manager.add_state_machine(sm)
    sms.append(sm)
core.state_machine_manager.active_state_machine_id = sms[1].state_machine_id
engine.start()
show("join", engine.join(30))
show("ran", core.global_variable_manager.get_variable("ran"), "outcomes", outcome(sms[0].root_state),
     outcome(sms[1].root_state))
engine.stop()
engine.start(sms[0].state_machine_id)
sms[0].join()
show("sm.join returned; root", outcome(sms[0].root_state))
show("engine join", engine.join(30))
show("ran", core.global_variable_manager.get_variable("ran"))
engine.stop()
