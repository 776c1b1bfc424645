"""step_mode, then step_into through every state down and up the hierarchy: what each step adds to the in-memory
history, the engine's mode after each, the run's end."""
import rafcon.core.singleton as core
from _helpers import Stepper, count_items, fmt, result, setup, show, wait_for
from _stepping_machine import machine

setup()
sm = machine()
core.state_machine_manager.add_state_machine(sm)
engine = core.state_machine_execution_engine
st = Stepper(sm)
engine.step_mode(sm.state_machine_id)
wait_for(lambda: count_items(st.history(), "CallItem", "ROOTXX", "CONTAINER") == 1, "the root to start")
st.report("step_mode")
st.step("step_into", "ReturnItem", "ROOTXX/AAAAAA")
st.step("step_into", "CallItem", "ROOTXX/CCCCCC", "CONTAINER")
st.step("step_into", "ReturnItem", "ROOTXX/CCCCCC/CONEXX")
st.step("step_into", "ReturnItem", "ROOTXX/CCCCCC", "EXECUTE")
st.step("step_into", "ReturnItem", "ROOTXX", "CONTAINER")
show("join ->", engine.join(10))
result(sm)
gvm = core.global_variable_manager
show("runs", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
