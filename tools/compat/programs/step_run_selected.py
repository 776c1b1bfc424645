"""run_selected_state: only the selected state (and what it contains) runs, from a stopped engine; then the
engine waits (the root does not go on) until it is stopped."""
import rafcon.core.singleton as core
from _helpers import Stepper, fmt, outcome, setup, show
from _stepping_machine import machine

setup()
sm = machine()
core.state_machine_manager.add_state_machine(sm)
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager
st = Stepper(sm)
st.step("run_selected_state", "ReturnItem", "ROOTXX/CCCCCC", "EXECUTE", "ROOTXX/CCCCCC", sm.state_machine_id)
show("finished_or_stopped", engine.finished_or_stopped(), "D ran", gvm.variable_exist("DDDDDD"))
engine.stop()
show("join after stop ->", engine.join(10))
st.report("after stop")
show("C outcome", outcome(sm.root_state.states["CCCCCC"]), "root outcome", outcome(sm.root_state))
show("runs", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
