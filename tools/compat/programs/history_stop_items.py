"""The history items after a stop: a hierarchy inside a barrier state, one branch waiting in preemptive_wait
when the engine stops; each item's outcome (the Return CONTAINER items show the outcome their state had
chosen), scoped data and input/output data, the final outcomes of the states."""
from rafcon.core.execution.execution_history_items import CallItem, ConcurrencyItem, ReturnItem
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import fmt, outcome, setup, show, wait_for

setup()
engine = core.state_machine_execution_engine
gvm = core.global_variable_manager


def ex(sid, body):
    s = ExecutionState(sid.lower(), state_id=sid)
    s.add_input_data_port("v", "int", 1)
    s.add_output_data_port("w", "int", 0)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + body
    return s


root = HierarchyState("root", state_id="ROOTST")
root.add_scoped_variable("k", "int", 7)
bar = BarrierConcurrencyState("bar", state_id="BARRIE")
h = HierarchyState("branch", state_id="BRANCH")
h.add_scoped_variable("m", "int", 3)
h.add_state(ex("FASTXX", "    outputs['w'] = inputs['v'] + 1\n    return 0\n"))
h.add_state(ex("WAITER", "    gvm.set_variable('waiting', True)\n    self.preemptive_wait()\n    return 0\n"))
h.set_start_state("FASTXX")
h.add_transition("FASTXX", 0, "WAITER", None)
h.add_transition("WAITER", 0, "BRANCH", 0)
h.add_data_flow("FASTXX", 1, "WAITER", 0)
bar.add_state(h)
bar.add_state(ex("SHORTX", "    outputs['w'] = 5\n    return 0\n"))
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
root.add_state(bar)
root.add_state(ex("NEVERX", "    return 0\n"))
root.set_start_state("BARRIE")
root.add_transition("BARRIE", 0, "NEVERX", None)
root.add_transition("NEVERX", 0, "ROOTST", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.variable_exist("waiting"), "the waiter")
# The short branch has ended before the stop (on a loaded machine it may still run when the waiter waits).
wait_for(lambda: bar.states["SHORTX"].final_outcome is not None, "the short branch")
engine.stop()
show("join ->", engine.join(10))
for s in (root, bar, h, h.states["WAITER"], bar.states["SHORTX"]):
    show("final outcome", s.state_id, outcome(s))


def walk(history, indent):
    for item in history:
        pad = "  " * indent
        if isinstance(item, (CallItem, ReturnItem)):
            o = getattr(item, "outcome", None)
            show(pad + type(item).__name__, item.path, item.call_type.name,
                 "outcome", None if o is None else "%d:%s" % (o.outcome_id, o.name),
                 "scoped", fmt({v.name: v.value for v in item.scoped_data.values()}),
                 "io", fmt(dict(item.child_state_input_output_data)))
            d = item.to_dict(pickled=False)
            if isinstance(item, ReturnItem):
                show(pad + "  to_dict outcome", d["outcome_id"], d["outcome_name"])
        else:
            show(pad + type(item).__name__, item.path)
        if isinstance(item, ConcurrencyItem):
            for i, branch in enumerate(item.execution_histories):
                show(pad + "  branch", i, len(branch))
                walk(branch, indent + 2)


walk(sm.execution_histories[0], 0)
