"""`rafcon.core.singleton`: the objects RAFCON keeps once per process.

* `global_variable_manager` — the global variables (in a running script: those of the script's machine).
* `library_manager` — the library roots (`initialize()` mounts `LIBRARY_PATHS` and `RAFCON_LIBRARY_PATH`).
* `state_machine_manager` — the machines of the process and the active one (in a running script,
  `get_active_state_machine()` is the script's machine).
* `state_machine_execution_engine` — runs the active machine (`start`, `stop`, `join`, the steps, ...; in a
  running script: the controls of the script's machine).
"""

import argparse
import threading

from rafcon_rs import _native
from rafcon.core.execution.execution_engine import ExecutionEngine
from rafcon.core.library_manager import LibraryManager
from rafcon.core.state_machine_manager import StateMachineManager

thread_identifier = threading.current_thread().ident
global_variable_manager = _native.gvm()
library_manager = LibraryManager.instance()
state_machine_manager = StateMachineManager.instance()
state_machine_execution_engine = ExecutionEngine.instance(state_machine_manager)
shut_down_signal = None
argument_parser = argparse.ArgumentParser(description="Start RAFCON", fromfile_prefix_chars="@")
