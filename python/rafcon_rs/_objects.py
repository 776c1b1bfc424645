"""The classes the Rust side makes objects of, collected in one place (imported when the first script
runs)."""

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, DeciderState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_elements.logical_port import Outcome
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
from rafcon.core.state_elements.scope import ScopedVariable, ScopedData
from rafcon.core.state_elements.transition import Transition
from rafcon.core.state_elements.data_flow import DataFlow
from rafcon.core.state_machine import StateMachine

# by the model's state type names (StateType::class_name)
STATE_CLASSES = {
    "ExecutionState": ExecutionState,
    "HierarchyState": HierarchyState,
    "BarrierConcurrencyState": BarrierConcurrencyState,
    "PreemptiveConcurrencyState": PreemptiveConcurrencyState,
    "LibraryState": LibraryState,
    "DeciderState": DeciderState,
}
