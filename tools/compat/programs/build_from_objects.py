"""States built from element objects, as generators do: InputDataPort/OutputDataPort/ScopedVariable/Outcome
objects passed to the constructors, Transition and DataFlow ids; then saved (file hashes)."""
from rafcon.core.state_elements.data_port import InputDataPort, OutputDataPort
from rafcon.core.state_elements.logical_port import Outcome
from rafcon.core.state_elements.scope import ScopedVariable
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

from _helpers import digest, show, tree

inputs = {0: InputDataPort("speed", "float", 1.0, 0), 1: InputDataPort("name", "str", "x", 1)}
outputs = {2: OutputDataPort("done", "bool", False, 2)}
outcomes = {0: Outcome(0, "success"), 1: Outcome(1, "retry"), -1: Outcome(-1, "aborted"),
            -2: Outcome(-2, "preempted")}
e = ExecutionState("from objects", state_id="OBJECT", input_data_ports=inputs, output_data_ports=outputs,
                   outcomes=outcomes)
show("ports", sorted(e.input_data_ports), sorted(e.output_data_ports), "outcomes", sorted(e.outcomes))
show("port parent", e.input_data_ports[0].parent is e)
h = HierarchyState("container", state_id="CONTAI", scoped_variables={5: ScopedVariable("mem", "int", 4, 5)},
                   outcomes={0: Outcome(0, "success"), -1: Outcome(-1, "aborted"), -2: Outcome(-2, "preempted")})
h.add_state(e)
h.set_start_state(e)
h.add_transition("OBJECT", 1, "OBJECT", None)
h.add_transition("OBJECT", 0, "CONTAI", 0)
tree(h)
storage.save_state_machine_to_path(StateMachine(h), "objects", delete_old_state_machine=True)
digest("objects")
