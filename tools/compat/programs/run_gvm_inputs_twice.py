"""A machine run twice through the singleton engine with other global variables: root inputs from `$name`
defaults, values passed down by data flows, scripts writing global variables the program reads after; what a
state keeps after its run (input_data as its script left it, output_data with undeclared keys, `error` after
an exception; a state without output ports), and the root's outputs."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, run, setup, show

setup()
gvm = core.global_variable_manager

root = HierarchyState("root", state_id="ROOTGI")
root.add_input_data_port("speed", "float", "$speed")
root.add_input_data_port("label", "str", "$label")
root.add_output_data_port("report", "str", "")
root.add_output_data_port("err", "object", None)
calc = ExecutionState("calc", state_id="CALCXX")
calc.add_input_data_port("speed", "float", 0.0)
calc.add_input_data_port("label", "str", "")
calc.add_output_data_port("report", "str", "")
calc.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    inputs['speed'] = inputs['speed'] * 2\n"
                    "    outputs['report'] = '%s at %s' % (inputs['label'], inputs['speed'])\n"
                    "    outputs['extra'] = [inputs['label']]\n"
                    "    gvm.set_variable('runs', gvm.get_variable('runs', default=0) + 1)\n"
                    "    return 'too fast' if inputs['speed'] > 10 else 0\n")
calc.add_outcome("too fast")
note = ExecutionState("note", state_id="NOTEXX")
note.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                    "    outputs['ignored'] = 1\n"
                    "    gvm.set_variable('noted', True)\n"
                    "    return 0\n")
fails = ExecutionState("fails", state_id="FAILSX")
fails.add_input_data_port("report", "str", "")
fails.add_output_data_port("partial", "int", 7)
fails.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['partial'] = 8\n"
                     "    raise OverflowError(inputs['report'])\n")
catch = ExecutionState("catch", state_id="CATCHX")
catch.add_input_data_port("error", "object", None)
catch.add_output_data_port("err", "object", None)
catch.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['err'] = repr(inputs['error'])\n"
                     "    return 0\n")
for s in (calc, note, fails, catch):
    root.add_state(s)
root.set_start_state(calc)
root.add_transition("CALCXX", 0, "NOTEXX", None)
root.add_transition("CALCXX", 1, "FAILSX", None)
root.add_transition("NOTEXX", 0, "ROOTGI", 0)
root.add_transition("FAILSX", -1, "CATCHX", None)
root.add_transition("CATCHX", 0, "ROOTGI", 0)
root.add_data_flow("ROOTGI", 0, "CALCXX", 0)
root.add_data_flow("ROOTGI", 1, "CALCXX", 1)
root.add_data_flow("CALCXX", 2, "ROOTGI", 2)
root.add_data_flow("CALCXX", 2, "FAILSX", 0)
root.add_data_flow("CATCHX", 1, "ROOTGI", 3)
sm = StateMachine(root)

for speed, label in ((2.5, "slow"), (7.0, "fast")):
    gvm.set_variable("speed", speed)
    gvm.set_variable("label", label)
    run(sm)
    show("run %s: root" % label, outcome(root), "outputs", fmt(dict(root.output_data)))
    show("run %s: ran" % label, executed(sm), "runs", gvm.get_variable("runs"),
         "noted", gvm.get_variable("noted", default=None))
    show("run %s: root inputs" % label, fmt(dict(root.input_data)))
    show("run %s: calc inputs" % label, fmt(dict(calc.input_data)), "outputs", fmt(dict(calc.output_data)))
    show("run %s: note outputs" % label, fmt(dict(note.output_data)))
    out = dict(fails.output_data)
    show("run %s: fails outputs" % label, sorted(out), fmt(out.get("partial")), type(out.get("error")).__name__)
