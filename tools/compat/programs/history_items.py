"""The in-memory execution history of a run: item classes (StateMachineStartItem, CallItem, ReturnItem), their
links, state references, outcomes, scoped data and input/output data, and to_dict (ids that embed a random
experiment id are only checked for their links, not printed)."""
import json

from rafcon.core.execution.execution_history_items import CallItem, HistoryItem, ReturnItem, StateMachineStartItem
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import fmt, history, run, setup, show

setup()
root = HierarchyState("root", state_id="ROOTHI")
root.description = "the root"
root.add_input_data_port("x", "int", 2)
root.add_output_data_port("y", "int", 0)
root.add_scoped_variable("acc", "int", 10)
a = ExecutionState("double", state_id="DOUBLE")
a.add_input_data_port("x", "int")
a.add_output_data_port("y", "int")
a.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['y'] = inputs['x'] * 2\n    return 0\n"
b = ExecutionState("add acc", state_id="ADDACC")
b.add_input_data_port("y", "int")
b.add_input_data_port("acc", "int")
b.add_output_data_port("acc", "int")
b.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['acc'] = inputs['y'] + inputs['acc']\n    return 0\n"
root.add_state(a)
root.add_state(b)
root.set_start_state(a)
root.add_transition("DOUBLE", 0, "ADDACC", None)
root.add_transition("ADDACC", 0, "ROOTHI", 0)
root.add_data_flow("ROOTHI", 0, "DOUBLE", 0)
root.add_data_flow("DOUBLE", 1, "ADDACC", 0)
root.add_data_flow("ROOTHI", 2, "ADDACC", 1)
root.add_data_flow("ADDACC", 2, "ROOTHI", 2)
root.add_data_flow("ADDACC", 2, "ROOTHI", 1)
sm = StateMachine(root)
run(sm)
history(sm)
h = sm.execution_histories[0]
show("len", len(h), "last is h[-1]", h.get_last_history_item() is h[-1])
# these embed a random experiment id, the time or the environment
VOLATILE = {"timestamp", "run_id", "history_item_id", "prev_history_item_id", "os_environment", "creation_time"}
prev = None
for item in h:
    show("--", type(item).__name__, "HistoryItem", isinstance(item, HistoryItem), "Call", isinstance(item, CallItem),
         "Return", isinstance(item, ReturnItem), "Start", isinstance(item, StateMachineStartItem))
    show("   state_reference is the state", item.state_reference is sm.get_state_by_path(item.path),
         "state_type", item.state_type, "prev linked", item.prev is prev, "next linked",
         prev is None or prev.next is item)
    if isinstance(item, (CallItem, ReturnItem)):
        show("   call_type", item.call_type.name, "scoped", fmt({v.name: v.value for v in item.scoped_data.values()}),
             "io", fmt(dict(item.child_state_input_output_data)))
    if isinstance(item, ReturnItem):
        show("   outcome", item.outcome.outcome_id, item.outcome.name)
    d = item.to_dict(pickled=False)
    show("   keys", sorted(d))
    show("   prev id linked", d["prev_history_item_id"] == (prev.history_item_id if prev else None))
    for k in sorted(d):
        if k in VOLATILE or k in ("scoped_data", "input_output_data", "semantic_data"):
            continue
        show("   %s = %s" % (k, fmt(d[k])))
    for k in ("scoped_data", "input_output_data"):
        if k in d:
            show("   %s = %s" % (k, fmt({n: json.loads(v) for n, v in d[k].items()})))
    prev = item
