"""Saving where it cannot: a path that is a file, a machine without a root; saving twice to the same folder
without delete_old_state_machine keeps foreign files."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import files, show, try_call

with open("a_file", "w") as f:
    f.write("not a folder")
sm = StateMachine(ExecutionState("s", state_id="SSSSSS"))
try_call("save onto a file", storage.save_state_machine_to_path, sm, "a_file")
show("the file is still", open("a_file").read())
os.makedirs("folder/extra")
with open("folder/extra/keep.txt", "w") as f:
    f.write("k")
storage.save_state_machine_to_path(sm, "folder")
show("foreign files kept", files("folder"))
try_call("save a machine without root", storage.save_state_machine_to_path, StateMachine(), "no_root")
show("no_root exists", os.path.exists("no_root"))
