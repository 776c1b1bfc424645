"""What the state objects say about a run, seen from the program: `state_execution_status` and `active` of each
state while one waits, after the end, after a stop; `final_outcome` of states that did not run this time;
`is_root_state`, `get_path()`, the machine's `execution_histories` count."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import outcome, setup, show, wait_for

setup()
gvm = core.global_variable_manager
engine = core.state_machine_execution_engine

root = HierarchyState("root", state_id="ROOTSS")
inner = HierarchyState("inner", state_id="INNERX")
waits = ExecutionState("waits", state_id="WAITSX")
waits.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    gvm.set_variable('waiting', True)\n"
                     "    if gvm.get_variable('wait', default=False):\n"
                     "        self.preemptive_wait()\n"
                     "    return 0 if gvm.get_variable('branch', default=0) == 0 else 'other'\n")
waits.add_outcome("other")
after = ExecutionState("after", state_id="AFTERX")
other = ExecutionState("other", state_id="OTHERX")
inner.add_state(waits)
inner.set_start_state(waits)
inner.add_transition("WAITSX", 0, "INNERX", 0)
inner.add_transition("WAITSX", 1, "INNERX", 0)
root.add_state(inner)
root.add_state(after)
root.add_state(other)
root.set_start_state(inner)
root.add_transition("INNERX", 0, "AFTERX", None)
root.add_transition("AFTERX", 0, "ROOTSS", 0)
root.add_transition("OTHERX", 0, "ROOTSS", 0)
sm = StateMachine(root)
core.state_machine_manager.add_state_machine(sm)
states = [root, inner, waits, after, other]


def report(label):
    show(label, ", ".join("%s:%s/%s/%s" % (s.name, s.state_execution_status.name, s.active, outcome(s))
                          for s in states))


report("before")
gvm.set_variable("wait", True)
engine.start(sm.state_machine_id)
wait_for(lambda: gvm.get_variable("waiting", default=False), "the state to wait")
report("waiting")
engine.stop()
engine.join(30)
report("after stop")
gvm.set_variable("wait", False)
gvm.set_variable("waiting", False)
engine.start(sm.state_machine_id)
engine.join(30)
engine.stop()
report("after a full run")
show("root", root.is_root_state, "waits", waits.is_root_state, waits.get_path(), "histories",
     len(sm.execution_histories))
