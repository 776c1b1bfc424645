"""Backward steps into a finished barrier concurrency state (from the state after it): every branch is taken
back, the history loses their items branch by branch; then a stop. The history with its branches after each
step, and what backward_execute saw."""
import time

from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import count_items, fmt, history_lines, outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager


def ex(sid):
    s = ExecutionState(sid, state_id=sid)
    s.add_input_data_port("n", "int", 0)
    s.add_output_data_port("n", "int", 0)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['n'] = inputs['n'] + 1\n    return 0\n\n"
                     "def backward_execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('back_%s', inputs['n'])\n") % sid
    return s


root = HierarchyState("root", state_id="ROOTBB")
root.add_scoped_variable("n", "int", 1)
bar = BarrierConcurrencyState("bar", state_id="BARRIE")
bar.add_input_data_port("n", "int", 0)
for sid in ("BONEXX", "BTWOXX"):
    bar.add_state(ex(sid))
    bar.add_data_flow("BARRIE", 0, sid, 0)
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
root.add_state(ex("FIRSTX"))
root.add_state(bar)
root.add_state(ex("LASTXX"))
root.set_start_state("FIRSTX")
root.add_transition("FIRSTX", 0, "BARRIE", None)
root.add_transition("BARRIE", 0, "LASTXX", None)
root.add_transition("LASTXX", 0, "ROOTBB", 0)
root.add_data_flow("ROOTBB", 0, "FIRSTX", 0)
root.add_data_flow("FIRSTX", 1, "ROOTBB", 0)
root.add_data_flow("ROOTBB", 0, "BARRIE", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)


def report(label):
    time.sleep(0.1)
    show(label, engine.status.execution_mode.name, fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}),
         "root", fmt({v.name: v.value for v in root.scoped_data.values()}))
    for line in history_lines(sm.execution_histories[-1]):
        show("   ", line)


def n(kind, path, call_type=None):
    return count_items(sm.execution_histories[-1], kind, path, call_type)


engine.step_mode(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and n("CallItem", "ROOTBB") == 1, "the root to start")
engine.step_over()
wait_for(lambda: n("ReturnItem", "ROOTBB/FIRSTX") == 1, "FIRSTX")
engine.step_over()
wait_for(lambda: n("ReturnItem", "ROOTBB/BARRIE", "EXECUTE") == 1, "BARRIE")
report("over BARRIE")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_BONEXX") and gvm.variable_exist("back_BTWOXX"), "the branches backwards")
report("back into BARRIE")
engine.stop()
show("join ->", engine.join(10))
show("root outcome", outcome(root), "LASTXX ran", n("CallItem", "ROOTBB/LASTXX"))
