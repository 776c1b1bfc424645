"""Errors through hierarchy and concurrency: a script raising deep inside nested hierarchies aborts each level
up to an error handler; in a barrier state the decider sees the child's error (child_errors,
get_errors_for_state_name) and decides; an aborting branch of a preemptive state wins the race; the error
object reaches the handler's `error` input and the root's outputs."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

from _helpers import executed, fmt, outcome, run, setup, show

setup()


def ex(name, sid, body):
    s = ExecutionState(name, state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + "".join("    %s\n" % l for l in body)
    return s


# 1. nested hierarchies: the error goes up until a level handles -1
root = HierarchyState("outer", state_id="OUTERX")
root.add_output_data_port("caught", "str", "")
mid = HierarchyState("middle", state_id="MIDDLE")
inner = HierarchyState("inner", state_id="INNERX")
boom = ex("boom", "BOOMXX", ["raise KeyError('deep')"])
inner.add_state(boom)
inner.set_start_state(boom)
inner.add_transition("BOOMXX", 0, "INNERX", 0)
mid.add_state(inner)
mid.set_start_state(inner)
mid.add_transition("INNERX", 0, "MIDDLE", 0)
handler = ex("handler", "HANDLR", ["outputs['caught'] = type(inputs['error']).__name__ + ':' + str(inputs['error'])",
                                   "return 0"])
handler.add_input_data_port("error", "object")
caught_port = handler.add_output_data_port("caught", "str")
root.add_state(mid)
root.add_state(handler)
root.set_start_state(mid)
root.add_transition("MIDDLE", 0, "OUTERX", 0)
root.add_transition("MIDDLE", -1, "HANDLR", None)
root.add_transition("HANDLR", 0, "OUTERX", 0)
root.add_data_flow("HANDLR", caught_port, "OUTERX", 0)
sm = run(StateMachine(root))
show("nested: root", outcome(root), "middle", outcome(mid), "inner", outcome(inner), "boom", outcome(boom))
show("nested: ran", executed(sm), "outputs", fmt(dict(root.output_data)))

# 2. a barrier state: one child raises, the decider reads the errors
bar = BarrierConcurrencyState("barrier", state_id="BARRIE")
bar.add_outcome("had errors", 5)
bar.add_state(ex("fine", "FINEXX", ["return 0"]))
bad = ex("bad", "BADXXX", ["raise ValueError('broken')"])
bar.add_state(bad)
bar.add_transition("BADXXX", -1, UNIQUE_DECIDER_STATE_ID, None)
decider = bar.states[UNIQUE_DECIDER_STATE_ID]
decider.add_outcome("errors seen", 3)
seen_port = decider.add_output_data_port("seen", "str", "")
decider.script_text = (
    "def execute(self, inputs, outputs, gvm):\n"
    "    errs = self.get_errors_for_state_name('bad')\n"
    "    outputs['seen'] = '%s|%s|%s' % (type(errs).__name__, sorted(self.child_errors.keys()),\n"
    "        self.get_errors_for_state_name('fine'))\n"
    "    return 3 if errs is not None else 0\n")
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 3, "BARRIE", 5)
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "BARRIE", 0)
bar_seen = bar.add_output_data_port("seen", "str", "")
bar.add_data_flow(UNIQUE_DECIDER_STATE_ID, seen_port, "BARRIE", bar_seen)
top = HierarchyState("top", state_id="TOPBAR")
top.add_state(bar)
top.set_start_state(bar)
top.add_transition("BARRIE", 5, "TOPBAR", 0)
top.add_transition("BARRIE", 0, "TOPBAR", 0)
sm = run(StateMachine(top))
show("barrier:", outcome(bar), "top", outcome(top), "bad", outcome(bad), "decider", outcome(decider))
show("barrier: decider saw", fmt(dict(bar.output_data)))

# 3. a preemptive state: the aborting branch finishes first and wins; the waiting one is preempted
pre = PreemptiveConcurrencyState("race", state_id="RACEXX")
waiter = ex("waiter", "WAITER", ["gvm.set_variable('waiting', True)", "self.preemptive_wait()", "return 0"])
fail = ex("fail", "FAILXX", ["import time",
                             "while not gvm.get_variable('waiting', default=False):",
                             "    time.sleep(0.01)",
                             "raise RuntimeError('lost')"])
pre.add_state(waiter)
pre.add_state(fail)
pre.add_transition("WAITER", 0, "RACEXX", 0)
pre.add_transition("FAILXX", 0, "RACEXX", 0)
root3 = HierarchyState("root3", state_id="ROOT3X")
root3.add_state(pre)
root3.set_start_state(pre)
root3.add_transition("RACEXX", 0, "ROOT3X", 0)
sm = run(StateMachine(root3))
show("preemptive:", outcome(pre), "root", outcome(root3), "fail", outcome(fail), "waiter", outcome(waiter))
out = dict(root3.output_data)
show("preemptive: root outputs", sorted(out), type(out.get("error")).__name__)
