"""rafcon.core.start.main with its command line: -o a machine, -c a config file; the machine runs to its end
(main then destroys the global variables); the machine found in the manager afterwards."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import outcome, show

root = ExecutionState("writer", state_id="WRITER")
root.add_output_data_port("out", "int", 0)
root.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    gvm.set_variable('seen', 1)\n"
                    "    with open('main_ran.txt', 'w') as f:\n"
                    "        f.write('ran %s' % gvm.get_variable('seen'))\n"
                    "    outputs['out'] = 3\n"
                    "    return 0\n")
storage.save_state_machine_to_path(StateMachine(root), "machine", delete_old_state_machine=True)
os.makedirs("cfg")
with open("cfg/config.yaml", "w") as f:
    f.write("TYPE: SM_CONFIG\nLIBRARY_PATHS: {}\n")

import rafcon.core.singleton as core
core.state_machine_manager.delete_all_state_machines()
from rafcon.core.start import main
main(["-o", "machine", "-c", os.path.join("cfg", "config.yaml")])
show("file written:", open("main_ran.txt").read())
sms = list(core.state_machine_manager.state_machines.values())
show("machines", len(sms), "root", sms[0].root_state.name, "outcome", outcome(sms[0].root_state),
     "output", sms[0].root_state.output_data.get("out"))
show("gvm after main", core.global_variable_manager.get_all_keys())
