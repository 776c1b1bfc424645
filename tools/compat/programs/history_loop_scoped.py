"""The in-memory history of a loop: a state run three times, each call/return pair with its run id, the
scoped data and input/output data every item carries (as RAFCON copies them), to_dict's data of each item."""
import json

from rafcon.core.execution.execution_history_items import CallItem, ReturnItem
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import fmt, result, run, setup, show

setup()
root = HierarchyState("loop", state_id="LOOPRT")
root.add_input_data_port("limit", "int", 3)
root.add_output_data_port("total", "int", 0)
root.add_scoped_variable("n", "int", 0)
root.add_scoped_variable("log", "list", [])
inc = ExecutionState("inc", state_id="INCREM")
inc.add_input_data_port("n", "int", 0)
inc.add_input_data_port("log", "list", [])
inc.add_output_data_port("n", "int", 0)
inc.add_output_data_port("log", "list", [])
inc.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                   "    outputs['n'] = inputs['n'] + 1\n"
                   "    outputs['log'] = inputs['log'] + [inputs['n']]\n"
                   "    return 0\n")
check = ExecutionState("check", state_id="CHECKS")
check.add_input_data_port("n", "int", 0)
check.add_input_data_port("limit", "int", 0)
check.add_outcome("again")
check.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    return 0 if inputs['n'] >= inputs['limit'] else 'again'\n")
root.add_state(inc)
root.add_state(check)
root.set_start_state("INCREM")
root.add_transition("INCREM", 0, "CHECKS", None)
root.add_transition("CHECKS", 1, "INCREM", None)
root.add_transition("CHECKS", 0, "LOOPRT", 0)
root.add_data_flow("LOOPRT", 2, "INCREM", 0)
root.add_data_flow("LOOPRT", 3, "INCREM", 1)
root.add_data_flow("INCREM", 2, "LOOPRT", 2)
root.add_data_flow("INCREM", 3, "LOOPRT", 3)
root.add_data_flow("LOOPRT", 2, "CHECKS", 0)
root.add_data_flow("LOOPRT", 0, "CHECKS", 1)
root.add_data_flow("INCREM", 2, "LOOPRT", 1)
sm = StateMachine(root)
run(sm)
result(sm)
h = sm.execution_histories[0]
show("items", len(h))
calls = {}
for item in h:
    if not isinstance(item, (CallItem, ReturnItem)):
        show(type(item).__name__)
        continue
    scoped = item.scoped_data
    show(type(item).__name__, item.path, item.call_type.name,
         "outcome", None if not isinstance(item, ReturnItem) or item.outcome is None else item.outcome.name)
    show("   scoped keys", sorted(scoped))
    show("   scoped", fmt({k: (v.name, v.value, v.from_state, v.data_port_type.__name__) for k, v in scoped.items()}))
    show("   io", fmt(dict(item.child_state_input_output_data)))
    d = item.to_dict(pickled=False)
    show("   to_dict scoped", fmt({k: json.loads(v) for k, v in d["scoped_data"].items()}))
    if isinstance(item, CallItem):
        calls[item.path] = calls.get(item.path, []) + [item.run_id]
    else:
        show("   run id of its call", item.run_id == calls[item.path][-1])
show("distinct run ids per state", fmt({p: len(set(r)) for p, r in calls.items()}))
show("root scoped data after the run", fmt({k: v.value for k, v in root.scoped_data.items()}))
