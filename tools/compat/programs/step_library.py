"""Stepping through a library state: step_over runs it whole, step_into enters its copy, step_out leaves it."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.library_state import LibraryState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import Stepper, count_items, result, setup, show, wait_for
from _libraries import make_libraries

setup({"mylib": make_libraries()})
root = HierarchyState("root", state_id="ROOTSL")
first = ExecutionState("first", state_id="FIRSTX")
first.script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
lib1 = LibraryState("mylib/tools", "counter", name="count a", state_id="LIBONE")
lib2 = LibraryState("mylib/tools", "counter", name="count b", state_id="LIBTWO")
lib2.input_data_port_runtime_values[0] = 2
lib2.use_runtime_value_input_data_ports[0] = True
for s in (first, lib1, lib2):
    root.add_state(s)
root.set_start_state(first)
root.add_transition("FIRSTX", 0, "LIBONE", None)
root.add_transition("LIBONE", 0, "LIBTWO", None)
root.add_transition("LIBTWO", 0, "ROOTSL", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine = core.state_machine_execution_engine
st = Stepper(sm)
engine.step_mode(sm.state_machine_id)
wait_for(lambda: count_items(st.history(), "CallItem", "ROOTSL", "CONTAINER") == 1, "the root to start")
st.report("step_mode")
st.step("step_over", "ReturnItem", "ROOTSL/FIRSTX")
st.step("step_over", "ReturnItem", "ROOTSL/LIBONE", "EXECUTE")
st.step("step_into", "CallItem", "ROOTSL/LIBTWO/COUNTL", "CONTAINER")
st.step("step_into", "ReturnItem", "ROOTSL/LIBTWO/COUNTL/INCREM")
st.step("step_out", "ReturnItem", "ROOTSL", "CONTAINER")
show("join ->", engine.join(10))
result(sm)
