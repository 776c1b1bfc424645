"""Loading what is not a machine: the exception class raised."""
import json
import os

from rafcon.core.storage import storage

from _helpers import show, try_call

try_call("missing folder", storage.load_state_machine_from_path, "does_not_exist")
os.makedirs("empty")
try_call("empty folder", storage.load_state_machine_from_path, "empty")
os.makedirs("broken")
with open("broken/statemachine.json", "w") as f:
    f.write("{ not json")
try_call("broken statemachine.json", storage.load_state_machine_from_path, "broken")
os.makedirs("no_root")
with open("no_root/statemachine.json", "w") as f:
    json.dump({"creation_time": "2020-01-01 00:00:00", "state_machine_version": None,
               "used_rafcon_version": "2.5.2"}, f)
try_call("no root state", storage.load_state_machine_from_path, "no_root")
show("done")
