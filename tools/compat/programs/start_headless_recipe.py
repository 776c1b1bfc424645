"""RAFCON's documented headless recipe: set up plugins, environment and configuration (a config.yaml of the
program's own), open a machine, set global variables, start it, wait until it has finished."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

import rafcon.core.start as start
import rafcon.core.singleton as core
from rafcon.core.config import global_config
from _helpers import fmt, result, show

root = HierarchyState("mission", state_id="MISSIO")
root.add_output_data_port("report", "str", "")
work = ExecutionState("work", state_id="WORKXX")
work.add_output_data_port("report", "str")
work.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    speed = gvm.get_variable('speed')\n"
                    "    gvm.set_variable('distance', speed * 3)\n"
                    "    outputs['report'] = 'drove %s at %s' % (gvm.get_variable('distance'), speed)\n"
                    "    return 0\n")
root.add_state(work)
root.set_start_state(work)
root.add_transition("WORKXX", 0, "MISSIO", 0)
root.add_data_flow("WORKXX", 0, "MISSIO", 0)
storage.save_state_machine_to_path(StateMachine(root), "mission", delete_old_state_machine=True)
core.state_machine_manager.delete_all_state_machines()

os.makedirs("config")
with open("config/config.yaml", "w") as f:
    f.write("TYPE: SM_CONFIG\nLIBRARY_PATHS: {}\nIN_MEMORY_EXECUTION_HISTORY_ENABLE: True\n")

start.pre_setup_plugins()
start.setup_environment()
start.setup_configuration(os.path.join("config", "config.yaml"))
show("config loaded: history", global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE"),
     "libraries", global_config.get_config_value("LIBRARY_PATHS"))
sm = start.open_state_machine("mission")
show("opened", type(sm).__name__, sm.root_state.name, "registered",
     core.state_machine_manager.get_state_machine(sm.state_machine_id) is sm)
core.global_variable_manager.set_variable("speed", 4)
start.start_state_machine(sm)
start.wait_for_state_machine_finished(sm)
core.state_machine_execution_engine.join(30)
result(sm)
gvm = core.global_variable_manager
show("gvm", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
show("mode", core.state_machine_execution_engine.status.execution_mode.name)
