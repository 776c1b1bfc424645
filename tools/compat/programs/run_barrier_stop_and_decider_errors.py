"""Barrier states at their edges: stopped while the children wait (does the decider run, what the barrier and the
root end on), a decider that raises (the barrier aborts, the error reaches the root's outputs), a decider that
returns an unknown outcome, and a child that is preempted by its own -2 return."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, run, setup, show, wait_for

setup()
gvm = core.global_variable_manager
engine = core.state_machine_execution_engine


def ex(name, sid, body):
    s = ExecutionState(name, state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + "".join("    %s\n" % l for l in body)
    return s


def barrier(sid, decider_body, children):
    b = BarrierConcurrencyState("barrier " + sid, state_id=sid)
    for c in children:
        b.add_state(c)
    d = b.states[UNIQUE_DECIDER_STATE_ID]
    d.script_text = "def execute(self, inputs, outputs, gvm):\n" + "".join("    %s\n" % l for l in decider_body)
    b.add_transition(UNIQUE_DECIDER_STATE_ID, 0, sid, 0)
    root = HierarchyState("root " + sid, state_id="R" + sid[1:])
    root.add_state(b)
    root.set_start_state(b)
    root.add_transition(sid, 0, root.state_id, 0)
    return root, b, d


# stopped while both children wait
root, b, d = barrier("BSTOPX", ["gvm.set_variable('decider ran', True)", "return 0"],
                     [ex("w1", "WONEXX", ["gvm.set_variable('w1 waits', True)", "self.preemptive_wait()", "return 0"]),
                      ex("w2", "WTWOXX", ["gvm.set_variable('w2 waits', True)", "self.preemptive_wait()", "return 0"])])
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.get_variable("w1 waits", default=False) and gvm.get_variable("w2 waits", default=False),
         "both children to wait")
engine.stop()
show("stop: join", engine.join(30))
show("stop: root", outcome(root), "barrier", outcome(b), "decider", outcome(d),
     "children", outcome(b.states["WONEXX"]), outcome(b.states["WTWOXX"]))
show("stop: decider ran", gvm.get_variable("decider ran", default=False), "ran", sorted(executed(sm)))
show("stop: root outputs", fmt(dict(root.output_data)))

# the decider raises
root, b, d = barrier("BRAISE", ["raise LookupError('cannot decide')"], [ex("ok", "OKXXXX", ["return 0"])])
root.add_output_data_port("error", "object", None)
sm = run(StateMachine(root))
out = dict(root.output_data)
show("decider raises: root", outcome(root), "barrier", outcome(b), "decider", outcome(d),
     "root outputs", sorted(out), type(out.get("error")).__name__)

# the decider returns an outcome it does not have
root, b, d = barrier("BUNKNO", ["return 'nope'"], [ex("ok", "OKXXXX", ["return 0"])])
sm = run(StateMachine(root))
show("unknown decider outcome: root", outcome(root), "barrier", outcome(b), "decider", outcome(d))

# a child returning -2 itself, its preempted outcome connected to the barrier's preempted outcome
root, b, d = barrier("BSELFP", ["return 0"], [ex("gives up", "GIVEUP", ["return -2"]), ex("ok", "OKXXXX", ["return 0"])])
b.add_transition("GIVEUP", -2, "BSELFP", -2)
sm = run(StateMachine(root))
show("child returns -2: root", outcome(root), "barrier", outcome(b), "decider", outcome(d),
     "child", outcome(b.states["GIVEUP"]), "ran", sorted(executed(sm)))
