"""Saving into the same folder after edits: removed states' folders disappear, renamed states move, scripts are
rewritten; delete_old_state_machine and as_copy."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import digest, files, show

root = HierarchyState("root", state_id="ROOTRS")
for sid in ("KEEPXX", "DROPXX", "RENAME"):
    root.add_state(ExecutionState(sid.lower(), state_id=sid))
root.set_start_state("KEEPXX")
sm = StateMachine(root)
storage.save_state_machine_to_path(sm, "m")
show(files("m"))
root.remove_state("DROPXX")
root.states["RENAME"].name = "new name"
root.states["KEEPXX"].script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
storage.save_state_machine_to_path(sm, "m")
show("-- after edits, saved again")
show(files("m"))
digest("m")
show("-- as copy into another folder")
storage.save_state_machine_to_path(sm, "copy", as_copy=True)
show("file_system_path still the first:", os.path.basename(sm.file_system_path))
show(files("copy"))
show("-- a stray file, delete_old_state_machine=True")
open("m/stray.txt", "w").write("x")
storage.save_state_machine_to_path(sm, "m", delete_old_state_machine=True)
show(files("m"))
