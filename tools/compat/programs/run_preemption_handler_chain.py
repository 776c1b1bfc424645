"""A preemptive concurrency state's losing branches with preemption handlers: a handler that is a hierarchy
(its children run un-preempted), a handler that leads to the branch's success outcome (the branch still ends
preempted), a branch without handler; the winner's outcome decides the container; scripts see
`self.preempted`; the handlers' outputs reach the losing branch's scope but not the container."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, run, setup, show

setup()
gvm = core.global_variable_manager


def ex(name, sid, body):
    s = ExecutionState(name, state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + "".join("    %s\n" % l for l in body)
    return s


def waiting(name, sid):
    return ex(name, sid, ["gvm.set_variable('%s waits', True)" % name, "self.preemptive_wait()",
                          "gvm.set_variable('%s preempted', self.preempted)" % name, "return 0"])


race = PreemptiveConcurrencyState("race", state_id="RACEPH")
race.add_outcome("won", 1)
winner = ex("winner", "WINNER", ["import time",
                                 "for n in ('slow1', 'slow2', 'slow3'):",
                                 "    while not gvm.get_variable(n + ' waits', default=False):",
                                 "        time.sleep(0.01)",
                                 "return 'done'"])
winner.add_outcome("done", 4)
race.add_state(winner)
race.add_transition("WINNER", 4, "RACEPH", 1)

# branch 1: the handler is a hierarchy of two states
b1 = HierarchyState("branch1", state_id="BRANC1")
b1.add_output_data_port("cleaned", "str", "no")
b1.add_state(waiting("slow1", "SLOW1X"))
b1.set_start_state("SLOW1X")
b1.add_transition("SLOW1X", 0, "BRANC1", 0)
handler = HierarchyState("handler", state_id="HANDL1")
handler.add_output_data_port("cleaned", "str", "")
h1 = ex("h1", "HONEXX", ["gvm.set_variable('h1 preempted', self.preempted)", "return 0"])
h2 = ex("h2", "HTWOXX", ["outputs['cleaned'] = 'yes'", "return 0"])
h2.add_output_data_port("cleaned", "str", "")
handler.add_state(h1)
handler.add_state(h2)
handler.set_start_state(h1)
handler.add_transition("HONEXX", 0, "HTWOXX", None)
handler.add_transition("HTWOXX", 0, "HANDL1", 0)
handler.add_data_flow("HTWOXX", 0, "HANDL1", 0)
b1.add_state(handler)
b1.add_transition("SLOW1X", -2, "HANDL1", None)
b1.add_transition("HANDL1", 0, "BRANC1", -2)
b1.add_data_flow("HANDL1", 0, "BRANC1", 0)
race.add_state(b1)
race.add_transition("BRANC1", 0, "RACEPH", 0)

# branch 2: the handler leads to the branch's success outcome
b2 = HierarchyState("branch2", state_id="BRANC2")
b2.add_state(waiting("slow2", "SLOW2X"))
b2.set_start_state("SLOW2X")
b2.add_transition("SLOW2X", 0, "BRANC2", 0)
b2.add_state(ex("to success", "TOSUCC", ["return 0"]))
b2.add_transition("SLOW2X", -2, "TOSUCC", None)
b2.add_transition("TOSUCC", 0, "BRANC2", 0)
race.add_state(b2)
race.add_transition("BRANC2", 0, "RACEPH", 0)

# branch 3: no handler
race.add_state(waiting("slow3", "SLOW3X"))
race.add_transition("SLOW3X", 0, "RACEPH", 0)

root = HierarchyState("root", state_id="ROOTPH")
root.add_state(race)
root.set_start_state(race)
root.add_transition("RACEPH", 1, "ROOTPH", 0)
root.add_transition("RACEPH", 0, "ROOTPH", 0)
sm = run(StateMachine(root))
show("race", outcome(race), "root", outcome(root), "winner", outcome(winner))
show("branch1", outcome(b1), "handler", outcome(handler), "h1", outcome(h1), "h2", outcome(h2),
     "outputs", fmt(dict(b1.output_data)))
show("branch2", outcome(b2), "to success", outcome(b2.states["TOSUCC"]))
show("slow3", outcome(race.states["SLOW3X"]))
show("gvm", fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys() if "preempted" in k}))
show("ran", sorted(executed(sm)))
