"""backward_step: the state stepped back over runs its backward_execute with the scoped data after it ran, the
history loses its items, the scoped data is restored; stepping on finishes the machine."""
import time

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import count_items, fmt, history_lines, result, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager


def adding(sid):
    s = ExecutionState(sid, state_id=sid)
    s.add_input_data_port("n", "int", 0)
    s.add_output_data_port("n", "int", 0)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('%s', gvm.get_variable('%s', default=0) + 1)\n"
                     "    outputs['n'] = inputs['n'] + 1\n"
                     "    return 0\n\n"
                     "def backward_execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('back_%s', inputs['n'])\n") % (sid, sid, sid)
    return s


root = HierarchyState("root", state_id="ROOTXX")
root.add_scoped_variable("n", "int", 0)
root.add_output_data_port("n", "int", 0)
for s in (adding("AAAAAA"), adding("BBBBBB"), adding("CCCCCC")):
    root.add_state(s)
root.set_start_state("AAAAAA")
root.add_transition("AAAAAA", 0, "BBBBBB", None)
root.add_transition("BBBBBB", 0, "CCCCCC", None)
root.add_transition("CCCCCC", 0, "ROOTXX", 0)
for sid in ("AAAAAA", "BBBBBB", "CCCCCC"):
    root.add_data_flow("ROOTXX", 0, sid, 0)
    root.add_data_flow(sid, 1, "ROOTXX", 0)
root.add_data_flow("CCCCCC", 1, "ROOTXX", 1)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)


def report(label):
    time.sleep(0.05)
    show(label, engine.status.execution_mode.name, fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}),
         "scoped", fmt({v.name: v.value for v in root.scoped_data.values()}))
    for line in history_lines(sm.execution_histories[-1]):
        show("   ", line)


def returned(path):
    return count_items(sm.execution_histories[-1], "ReturnItem", path)


engine.step_mode(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and count_items(sm.execution_histories[-1], "CallItem", "ROOTXX") == 1,
         "the root to start")
report("step_mode")
engine.step_over()
wait_for(lambda: returned("ROOTXX/AAAAAA") == 1, "A")
report("step_over")
engine.step_over()
wait_for(lambda: returned("ROOTXX/BBBBBB") == 1, "B")
report("step_over")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_BBBBBB") and returned("ROOTXX/BBBBBB") == 0, "B backwards")
report("backward_step")
engine.step_over()
wait_for(lambda: returned("ROOTXX") == 1, "the end")
report("step_over")
show("join ->", engine.join(10))
result(sm)
