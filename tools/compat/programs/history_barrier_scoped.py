"""History items of a barrier concurrency state inside a hierarchy: the branches' call and return items with
the barrier's scoped data and their inputs and outputs, the container items, the decider's results."""
from rafcon.core.execution.execution_history_items import CallItem, ConcurrencyItem, ReturnItem
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

from _helpers import fmt, result, run, setup, show

setup()
root = HierarchyState("root", state_id="ROOTBS")
root.add_input_data_port("seed", "int", 5)
root.add_output_data_port("sum", "int", 0)
bar = BarrierConcurrencyState("bar", state_id="BARRIE")
bar.add_input_data_port("seed", "int", 0)
bar.add_output_data_port("sum", "int", 0)
bar.add_scoped_variable("acc", "int", 100)
# the second branch waits for the first, so that they end (and are joined) in the same order every time
for sid, factor, body in (("TWICEX", 2, "    gvm.set_variable('twice_done', True)\n"),
                          ("THRICE", 3, "    while not gvm.variable_exist('twice_done'):\n"
                                        "        self.preemptive_wait(0.01)\n")):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.add_input_data_port("v", "int", 0)
    s.add_output_data_port("r", "int", 0)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n" + body +
                     "    outputs['r'] = inputs['v'] * %d\n    return 0\n") % factor
    bar.add_state(s)
    bar.add_data_flow("BARRIE", 0, sid, 0)
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
bar.add_data_flow("THRICE", 1, "BARRIE", 1)
root.add_state(bar)
root.set_start_state("BARRIE")
root.add_transition("BARRIE", 0, "ROOTBS", 0)
root.add_data_flow("ROOTBS", 0, "BARRIE", 0)
root.add_data_flow("BARRIE", 1, "ROOTBS", 1)
sm = StateMachine(root)
run(sm)
result(sm)


def walk(history, indent):
    for item in history:
        pad = "  " * indent
        if isinstance(item, (CallItem, ReturnItem)):
            show(pad + type(item).__name__, item.path, item.call_type.name,
                 "scoped", fmt({v.name: v.value for v in item.scoped_data.values()}),
                 "io", fmt(dict(item.child_state_input_output_data)))
        else:
            show(pad + type(item).__name__, item.path)
        if isinstance(item, ConcurrencyItem):
            for i, branch in enumerate(item.execution_histories):
                show(pad + "  branch", i, len(branch))
                walk(branch, indent + 2)


walk(sm.execution_histories[0], 0)
