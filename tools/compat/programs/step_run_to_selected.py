"""run_to_selected_state: the run stops before the selected state (it is not executed), a step runs it; then
start() runs to the end."""
import rafcon.core.singleton as core
from _helpers import Stepper, fmt, result, setup, show
from _stepping_machine import machine

setup()
sm = machine()
core.state_machine_manager.add_state_machine(sm)
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
st = Stepper(sm)
st.step("run_to_selected_state", "ReturnItem", "ROOTXX/CCCCCC/CONEXX", None, "ROOTXX/CCCCCC/CTWOXX",
        sm.state_machine_id)
show("CTWOXX ran:", gvm.variable_exist("CTWOXX"))
st.step("step_over", "ReturnItem", "ROOTXX/CCCCCC", "EXECUTE")
st.step("start", "ReturnItem", "ROOTXX", "CONTAINER")
show("join ->", engine.join(10))
result(sm)
show("runs", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
