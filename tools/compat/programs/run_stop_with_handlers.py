"""Stopping a running machine from the program: every level is preempted, each preemption handler behind a -2
outcome runs un-preempted (also below a preemptive concurrency state whose other branch returns first), the
root ends `preempted`; its outputs and final_outcome after the stop; a second run of the same machine after
the stop starts fresh."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, setup, show, wait_for

setup()
gvm = core.global_variable_manager
engine = core.state_machine_execution_engine


def ex(name, sid, body):
    s = ExecutionState(name, state_id=sid)
    s.script_text = "def execute(self, inputs, outputs, gvm):\n" + "".join("    %s\n" % l for l in body)
    return s


root = HierarchyState("root", state_id="ROOTST")
root.add_output_data_port("result", "str", "root default")
root.add_output_data_port("count", "int", -1)
race = PreemptiveConcurrencyState("race", state_id="RACEST")
search = HierarchyState("search", state_id="SEARCH")
work = ex("work", "WORKXX", ["gvm.set_variable('working', True)",
                             "preempted = self.preemptive_wait()",
                             "gvm.set_variable('work saw preemption', preempted)",
                             "return 0"])
cleanup = ex("cleanup", "CLEANU", ["gvm.set_variable('cleaned', not self.preempted)", "return 0"])
search.add_state(work)
search.add_state(cleanup)
search.set_start_state(work)
search.add_transition("WORKXX", 0, "SEARCH", 0)
search.add_transition("WORKXX", -2, "CLEANU", None)
search.add_transition("CLEANU", 0, "SEARCH", -2)
timer = ex("timer", "TIMERX", ["self.preemptive_wait()", "return 0"])
race.add_state(search)
race.add_state(timer)
race.add_transition("SEARCH", 0, "RACEST", 0)
race.add_transition("TIMERX", 0, "RACEST", 0)
race_handler = ex("race handler", "RHANDL", ["gvm.set_variable('race handled', True)", "return 0"])
root.add_state(race)
root.add_state(race_handler)
root.set_start_state(race)
root.add_transition("RACEST", 0, "ROOTST", 0)
root.add_transition("RACEST", -2, "RHANDL", None)
root.add_transition("RHANDL", 0, "ROOTST", -2)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)

for n in range(2):
    for key in ("working", "cleaned", "race handled", "work saw preemption"):
        if gvm.variable_exist(key):
            gvm.delete_variable(key)
    engine.start(sm.state_machine_id)
    wait_for(lambda: gvm.get_variable("working", default=False), "work to start")
    engine.stop()
    show("run %d: join" % n, engine.join(30))
    show("run %d: root" % n, outcome(root), "race", outcome(race), "search", outcome(search),
         "timer", outcome(timer))
    show("run %d: handlers" % n, "cleanup", outcome(cleanup), "race handler", outcome(race_handler))
    show("run %d: gvm" % n, fmt({k: gvm.get_variable(k) for k in gvm.get_all_keys()}))
    show("run %d: root outputs" % n, fmt(dict(root.output_data)))
    show("run %d: ran" % n, sorted(executed(sm)))
    show("run %d: finished_or_stopped" % n, engine.finished_or_stopped())
