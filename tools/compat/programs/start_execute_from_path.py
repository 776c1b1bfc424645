"""execute_state_machine_from_path: loads, registers, runs and waits; with start_state_path it starts at a
child; an engine given a machine object instead."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

import rafcon.core.singleton as core
from _helpers import executed, result, setup, show, try_call

setup()
root = HierarchyState("three", state_id="THREEX")
root.add_output_data_port("trail", "list", [])
root.add_scoped_variable("trail", "list", [])
prev = None
for sid in ("STEPAA", "STEPBB", "STEPCC"):
    s = ExecutionState(sid, state_id=sid)
    s.add_input_data_port("trail", "list", [])
    s.add_output_data_port("trail", "list")
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['trail'] = inputs['trail'] + [self.name]\n"
                     "    return 0\n")
    root.add_state(s)
    root.add_data_flow("THREEX", 1, sid, 0)
    root.add_data_flow(sid, 1, "THREEX", 1)
    root.add_data_flow(sid, 1, "THREEX", 0)
    if prev:
        root.add_transition(prev, 0, sid, None)
    else:
        root.set_start_state(sid)
    prev = sid
root.add_transition(prev, 0, "THREEX", 0)
storage.save_state_machine_to_path(StateMachine(root), "three", delete_old_state_machine=True)
engine = core.state_machine_execution_engine
sm = engine.execute_state_machine_from_path(path="three")
show("returned", type(sm).__name__, "registered", sm.state_machine_id in core.state_machine_manager.state_machines)
result(sm)
show("executed", executed(sm), "mode", engine.status.execution_mode.name)
core.state_machine_manager.remove_state_machine(sm.state_machine_id)
sm2 = engine.execute_state_machine_from_path(path="three", start_state_path="THREEX/STEPBB")
result(sm2)
show("executed", executed(sm2))
sm3 = engine.execute_state_machine_from_path(state_machine=sm2)
show("same machine again", sm3 is sm2, "histories", len(sm2.execution_histories))
result(sm2)
try_call("neither machine nor path", engine.execute_state_machine_from_path)
