"""Backward steps through a nested hierarchy: step into it and through it, then back into it, over its
children and out of it; the history and the scoped data (of the root and of the inner hierarchy) after each
step; then a stop."""
import time

from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import count_items, fmt, history_lines, outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager


def adding(sid, step):
    s = ExecutionState(sid, state_id=sid)
    s.add_input_data_port("n", "int", 0)
    s.add_output_data_port("n", "int", 0)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['n'] = inputs['n'] + %d\n"
                     "    return 0\n\n"
                     "def backward_execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('back_%s', inputs['n'])\n") % (step, sid)
    return s


root = HierarchyState("root", state_id="ROOTNB")
root.add_scoped_variable("n", "int", 1)
inner = HierarchyState("inner", state_id="INNERH")
inner.add_input_data_port("n", "int", 0)
inner.add_output_data_port("n", "int", 0)
inner.add_scoped_variable("k", "int", 0)
for s in (adding("XXXXXX", 10), adding("YYYYYY", 100)):
    inner.add_state(s)
inner.set_start_state("XXXXXX")
inner.add_transition("XXXXXX", 0, "YYYYYY", None)
inner.add_transition("YYYYYY", 0, "INNERH", 0)
inner.add_data_flow("INNERH", 0, "XXXXXX", 0)
inner.add_data_flow("XXXXXX", 1, "YYYYYY", 0)
inner.add_data_flow("XXXXXX", 1, "INNERH", 2)
inner.add_data_flow("YYYYYY", 1, "INNERH", 1)
first = adding("FIRSTX", 1)
last = adding("LASTXX", 1000)
root.add_state(first)
root.add_state(inner)
root.add_state(last)
root.set_start_state("FIRSTX")
root.add_transition("FIRSTX", 0, "INNERH", None)
root.add_transition("INNERH", 0, "LASTXX", None)
root.add_transition("LASTXX", 0, "ROOTNB", 0)
root.add_data_flow("ROOTNB", 0, "FIRSTX", 0)
root.add_data_flow("FIRSTX", 1, "ROOTNB", 0)
root.add_data_flow("ROOTNB", 0, "INNERH", 0)
root.add_data_flow("INNERH", 1, "ROOTNB", 0)
root.add_data_flow("ROOTNB", 0, "LASTXX", 0)
root.add_data_flow("LASTXX", 1, "ROOTNB", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)


def report(label):
    time.sleep(0.05)
    show(label, engine.status.execution_mode.name,
         fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}),
         "root", fmt({v.name: v.value for v in root.scoped_data.values()}),
         "inner", fmt({k: v.value for k, v in inner.scoped_data.items()}))
    for line in history_lines(sm.execution_histories[-1]):
        show("   ", line)


def n(kind, path, call_type=None):
    return count_items(sm.execution_histories[-1], kind, path, call_type)


engine.step_mode(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and n("CallItem", "ROOTNB") == 1, "the root to start")
engine.step_over()
wait_for(lambda: n("ReturnItem", "ROOTNB/FIRSTX") == 1, "FIRSTX")
report("over FIRSTX")
engine.step_into()
wait_for(lambda: n("CallItem", "ROOTNB/INNERH", "CONTAINER") == 1, "into INNERH")
report("into INNERH")
engine.step_into()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH/XXXXXX") == 1, "XXXXXX")
report("into XXXXXX")
engine.step_into()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH/YYYYYY") == 1, "YYYYYY")
report("into YYYYYY")
engine.backward_step()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH") == 0, "INNERH re-entered backwards")
report("back into INNERH")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_YYYYYY"), "YYYYYY backwards")
report("back YYYYYY")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_XXXXXX"), "XXXXXX backwards")
report("back XXXXXX")
engine.stop()
show("join ->", engine.join(10))
show("root outcome", outcome(root), "inner outcome", outcome(inner), "LASTXX ran", gvm.variable_exist("LASTXX"))
