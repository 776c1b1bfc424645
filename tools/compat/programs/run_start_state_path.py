"""Starting a machine at a state path (engine.start(sm_id, start_state_path)): the states before it do not run,
also inside a nested hierarchy."""
import rafcon.core.singleton as core
from _helpers import executed, fmt, history, result, run, setup, show
from _stepping_machine import machine

setup()
sm = machine()
run(sm, start_state_path="ROOTXX/DDDDDD")
result(sm)
show("executed", executed(sm))
run(sm, start_state_path="ROOTXX/CCCCCC/CTWOXX")
show("executed", executed(sm))
history(sm)
gvm = core.global_variable_manager
show("runs", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
