"""The machine of the nested stepping programs (step_back_nested, step_forward_after_back): root ROOTNB runs
FIRSTX, the hierarchy INNERH (XXXXXX, YYYYYY, with scoped data) and LASTXX, each adding to the root's `n`, each
backward_execute recording what it got; registered with the machine manager when imported. `report` shows the
mode, the global variables, both scoped data tables and the history; `n` counts history items."""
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
