"""step_over over a whole hierarchy, step_into into one, step_out of it: what each step adds to the history."""
import rafcon.core.singleton as core
from _helpers import Stepper, count_items, fmt, result, setup, show, wait_for
from _stepping_machine import machine

setup()
sm = machine()
core.state_machine_manager.add_state_machine(sm)
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
st = Stepper(sm)
engine.step_mode(sm.state_machine_id)
wait_for(lambda: count_items(st.history(), "CallItem", "ROOTXX", "CONTAINER") == 1, "the root to start")
st.report("step_mode")
st.step("step_over", "ReturnItem", "ROOTXX/AAAAAA")
st.step("step_over", "ReturnItem", "ROOTXX/CCCCCC", "EXECUTE")
show("runs after stepping over C", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
st.step("step_over", "ReturnItem", "ROOTXX", "CONTAINER")
show("join ->", engine.join(10))
result(sm)
engine.stop()
show("-- second run: into C, out of it")
gvm.delete_variable("AAAAAA")
st.shown = 0
engine.step_mode(sm.state_machine_id)
wait_for(lambda: len(sm.execution_histories) == 2 and
         count_items(st.history(), "CallItem", "ROOTXX", "CONTAINER") == 1, "the second run to start")
st.report("step_mode")
st.step("step_over", "ReturnItem", "ROOTXX/AAAAAA")
st.step("step_into", "CallItem", "ROOTXX/CCCCCC", "CONTAINER")
st.step("step_into", "ReturnItem", "ROOTXX/CCCCCC/CONEXX")
st.step("step_out", "ReturnItem", "ROOTXX/CCCCCC", "EXECUTE")
show("mode after step_out", engine.status.execution_mode.name)
st.step("step_out", "ReturnItem", "ROOTXX", "CONTAINER")
show("join ->", engine.join(10))
result(sm)
show("runs", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
show("histories", len(sm.execution_histories))
