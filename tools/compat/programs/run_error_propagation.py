"""A script raising: the state leaves on `aborted`, the error reaches an error handler as its `error` input, an
unhandled error propagates to the root (its outputs then hold the error)."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import executed, fmt, outcome, run, setup, show

setup()


def failing(sid):
    s = ExecutionState("Fail " + sid, state_id=sid)
    s.add_output_data_port("never", "int", 1)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    outputs['never'] = 2\n"
                     "    raise RuntimeError('gripper jammed')\n")
    return s


handled = HierarchyState("Handled", state_id="HANDLE")
handled.add_output_data_port("kind", "str", "")
f = failing("FAILAA")
h = ExecutionState("Handler", state_id="HANDLR")
h.add_input_data_port("error", "object")
h.add_output_data_port("kind", "str")
h.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    e = inputs['error']\n"
                 "    outputs['kind'] = type(e).__name__ + ':' + str(e)\n"
                 "    gvm.set_variable('handled', isinstance(e, RuntimeError))\n"
                 "    return 0\n")
handled.add_state(f)
handled.add_state(h)
handled.set_start_state(f)
handled.add_transition("FAILAA", -1, "HANDLR", None)
handled.add_transition("FAILAA", 0, "HANDLE", 0)
handled.add_transition("HANDLR", 0, "HANDLE", 0)
handled.add_data_flow("HANDLR", 1, "HANDLE", 0)
sm = StateMachine(handled)
run(sm)
show("handled: outcome", outcome(handled), "outputs", fmt(dict(handled.output_data)))
show("failing state: outcome", outcome(f), "output error class",
     type(f.output_data.get("error")).__name__, "never", f.output_data.get("never"))
show("gvm handled", core.global_variable_manager.get_variable("handled"))
show("executed", executed(sm))

unhandled = HierarchyState("Unhandled", state_id="UNHAND")
unhandled.add_output_data_port("x", "int", 7)
inner = HierarchyState("Inner", state_id="INNERX")
g = failing("FAILBB")
inner.add_state(g)
inner.set_start_state(g)
inner.add_transition("FAILBB", 0, "INNERX", 0)
unhandled.add_state(inner)
unhandled.set_start_state(inner)
unhandled.add_transition("INNERX", 0, "UNHAND", 0)
sm2 = StateMachine(unhandled)
run(sm2)
show("unhandled: outcome", outcome(unhandled), "inner outcome", outcome(inner))
out = dict(unhandled.output_data)
show("root output keys", sorted(out), "error class", type(out.get("error")).__name__,
     "error text", str(out.get("error")))
show("executed", executed(sm2))
