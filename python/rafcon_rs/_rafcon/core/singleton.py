"""`rafcon.core.singleton`: the objects RAFCON keeps once per process, as scripts use them.

* `global_variable_manager` — the global variables of the machine whose script calls it (outside a
  script: the process's).
* `state_machine_execution_engine` — the engine controls (`pause`, `start`, `stop`, `step_mode`, `status`,
  `finished_or_stopped`), acting on the machine whose script calls them.
* `state_machine_manager` — `get_active_state_machine()`: the machine of the calling script.
"""

from rafcon_rs import _native
from rafcon.core.execution.execution_engine import ExecutionEngine


class StateMachineManager(object):
    """What scripts use of RAFCON's state machine manager."""

    def get_active_state_machine(self):
        return _native.current_machine()

    @property
    def active_state_machine_id(self):
        sm = _native.current_machine()
        return None if sm is None else sm.state_machine_id

    @property
    def state_machines(self):
        sm = _native.current_machine()
        return {} if sm is None else {sm.state_machine_id: sm}

    def get_state_machine(self, state_machine_id):
        return self.state_machines.get(state_machine_id)


global_variable_manager = _native.gvm()
state_machine_manager = StateMachineManager()
state_machine_execution_engine = ExecutionEngine()
shut_down_signal = None
