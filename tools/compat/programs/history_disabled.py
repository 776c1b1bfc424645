"""IN_MEMORY_EXECUTION_HISTORY_ENABLE off: the run works, the machine keeps no history items; backward stepping
is refused."""
from rafcon.core.config import global_config
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import result, run, setup, show

setup()
global_config.set_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE", False)
show("config", global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE"))
root = HierarchyState("root", state_id="ROOTHD")
root.add_output_data_port("r", "int", 0)
s = ExecutionState("s", state_id="SSSSSS")
s.add_output_data_port("r", "int")
s.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['r'] = 5\n    return 0\n"
root.add_state(s)
root.set_start_state(s)
root.add_transition("SSSSSS", 0, "ROOTHD", 0)
root.add_data_flow("SSSSSS", 0, "ROOTHD", 0)
sm = StateMachine(root)
run(sm)
result(sm)
show("histories", len(sm.execution_histories), [len(h) for h in sm.execution_histories])
