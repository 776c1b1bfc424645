"""execute_state_machine_from_path with a start state path two levels down: the containers above it run from
that child on (inputs not reached by data keep their defaults), the root's outputs and outcome, which states
ran; started without waiting, then joined; a path whose last id names no state (followed as far as it goes)."""
import os

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine
from rafcon.core.storage import storage

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, setup, show, try_call

setup()
gvm = core.global_variable_manager


def ex(name, sid, ret=0):
    s = ExecutionState(name, state_id=sid)
    s.add_input_data_port("n", "int", 0)
    s.add_output_data_port("n", "int", 0)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['n'] = inputs['n'] + 1\n"
                     "    gvm.set_variable('last', self.name)\n"
                     "    return %d\n" % ret)
    return s


root = HierarchyState("root", state_id="ROOTNP")
root.add_input_data_port("start", "int", 100)
root.add_output_data_port("n", "int", -1)
first = ex("first", "FIRSTX")
inner = HierarchyState("inner", state_id="INNERX")
inner.add_input_data_port("n", "int", 10)
inner.add_output_data_port("n", "int", -1)
i1, i2, i3 = ex("i1", "IONEXX"), ex("i2", "ITWOXX"), ex("i3", "ITHREE")
for s in (i1, i2, i3):
    inner.add_state(s)
inner.set_start_state(i1)
inner.add_transition("IONEXX", 0, "ITWOXX", None)
inner.add_transition("ITWOXX", 0, "ITHREE", None)
inner.add_transition("ITHREE", 0, "INNERX", 0)
inner.add_data_flow("INNERX", 0, "IONEXX", 0)
inner.add_data_flow("IONEXX", 1, "ITWOXX", 0)
inner.add_data_flow("ITWOXX", 1, "ITHREE", 0)
inner.add_data_flow("ITHREE", 1, "INNERX", 1)
last = ex("last", "LASTXX")
for s in (first, inner, last):
    root.add_state(s)
root.set_start_state(first)
root.add_transition("FIRSTX", 0, "INNERX", None)
root.add_transition("INNERX", 0, "LASTXX", None)
root.add_transition("LASTXX", 0, "ROOTNP", 0)
root.add_data_flow("ROOTNP", 0, "FIRSTX", 0)
root.add_data_flow("FIRSTX", 1, "INNERX", 0)
root.add_data_flow("INNERX", 1, "LASTXX", 0)
root.add_data_flow("LASTXX", 1, "ROOTNP", 1)
folder = os.path.join(os.getcwd(), "nested_path")
storage.save_state_machine_to_path(StateMachine(root), folder)

engine = core.state_machine_execution_engine
sm = engine.execute_state_machine_from_path(path=folder)
show("whole run:", outcome(sm.root_state), fmt(dict(sm.root_state.output_data)), executed(sm))
engine.stop()
core.state_machine_manager.remove_state_machine(sm.state_machine_id)

sm = engine.execute_state_machine_from_path(path=folder, start_state_path="ROOTNP/INNERX/ITWOXX")
show("from i2:", outcome(sm.root_state), fmt(dict(sm.root_state.output_data)), executed(sm))
inner_run = sm.root_state.states["INNERX"]
show("from i2: inner", outcome(inner_run), fmt(dict(inner_run.output_data)), "gvm last", gvm.get_variable("last"))
engine.stop()
core.state_machine_manager.remove_state_machine(sm.state_machine_id)

sm = engine.execute_state_machine_from_path(path=folder, start_state_path="ROOTNP/LASTXX",
                                            wait_for_execution_finished=False)
show("not waiting: joined", engine.join(30))
show("from last:", outcome(sm.root_state), fmt(dict(sm.root_state.output_data)), executed(sm))
engine.stop()
core.state_machine_manager.remove_state_machine(sm.state_machine_id)

sm = engine.execute_state_machine_from_path(path=folder, start_state_path="ROOTNP/INNERX/NOPEXX")
show("path ending in no state:", outcome(sm.root_state), fmt(dict(sm.root_state.output_data)), executed(sm))
engine.stop()
core.state_machine_manager.remove_state_machine(sm.state_machine_id)
