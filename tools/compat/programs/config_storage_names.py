"""STORAGE_PATH_WITH_STATE_NAME and MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH: the folder names a saved machine
gets (state names cleaned of characters that cannot be in a path)."""
from rafcon.core.config import global_config
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import files, show


def machine():
    root = HierarchyState("root of all", state_id="ROOTNM")
    for sid, name in (("ODDCHR", "a:b*c?<d>|e\\f"), ("SPACES", "  many   spaces  "), ("UMLAUT", "Grüße"),
                      ("LONGXX", "a rather long state name that goes on")):
        root.add_state(ExecutionState(name, state_id=sid))
    return StateMachine(root)


storage.save_state_machine_to_path(machine(), "default", delete_old_state_machine=True)
show("default", files("default"))
global_config.set_config_value("MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH", 8)
storage.save_state_machine_to_path(machine(), "short", delete_old_state_machine=True)
show("max 8", files("short"))
global_config.set_config_value("STORAGE_PATH_WITH_STATE_NAME", False)
storage.save_state_machine_to_path(machine(), "ids", delete_old_state_machine=True)
show("ids only", files("ids"))
