"""The global variable manager's locks: lock_variable (access keys, non-blocking second lock), locked set/get
with the right and a wrong key, delete and unlock of locked or unknown variables, and scripts in a barrier
state's branches that update one counter under the lock (the count is exact)."""
from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import fmt, outcome, run, setup, show, try_call

setup()
gvm = core.global_variable_manager
gvm.set_variable("counter", 0)
gvm.set_variable("shared", [1])
key = gvm.lock_variable("counter")
show("lock: key is", type(key).__name__, "locked", gvm.is_locked("counter"), gvm.is_locked("shared"))
try_call("second lock without blocking", gvm.lock_variable, "counter")
try_call("lock of an unknown variable", gvm.lock_variable, "nope")
try_call("set_locked_variable with the key", gvm.set_locked_variable, "counter", key, 5)
try_call("get_locked_variable with the key", gvm.get_locked_variable, "counter", key)
try_call("set_variable with a wrong key", gvm.set_variable, "counter", 6, access_key="wrong")
try_call("get_variable with a wrong key", gvm.get_variable, "counter", access_key="wrong")
try_call("delete a locked variable", gvm.delete_variable, "counter")
try_call("unlock with a wrong key", gvm.unlock_variable, "counter", "wrong")
try_call("unlock with the key", gvm.unlock_variable, "counter", key)
show("after unlock: locked", gvm.is_locked("counter"), "value", gvm.get_variable("counter"))
try_call("unlock again (not locked)", gvm.unlock_variable, "counter", key)
try_call("forced unlock of a free variable", gvm.unlock_variable, "counter", None, True)
try_call("get per reference of a value stored by value", gvm.get_variable, "shared", per_reference=True)
gvm.set_variable("by_ref", [1, 2], per_reference=True)
ref = gvm.get_variable("by_ref", per_reference=True)
ref.append(3)
show("per reference: changed in place", fmt(gvm.get_variable("by_ref")))
copy = gvm.get_variable("shared")
copy.append(99)
show("by value: unchanged", fmt(gvm.get_variable("shared")))
try_call("delete an unknown variable", gvm.delete_variable, "nope")
show("exists", gvm.variable_exist("counter"), gvm.variable_exists("nope"))

bar = BarrierConcurrencyState("count together", state_id="COUNTS")
for n in range(3):
    s = ExecutionState("adder %d" % n, state_id="ADDER%d" % n)
    s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                     "    for _ in range(50):\n"
                     "        k = gvm.lock_variable('counter', block=True)\n"
                     "        v = gvm.get_locked_variable('counter', k)\n"
                     "        gvm.set_locked_variable('counter', k, v + 1)\n"
                     "        gvm.unlock_variable('counter', k)\n"
                     "    return 0\n")
    bar.add_state(s)
decider = bar.states[UNIQUE_DECIDER_STATE_ID]
decider.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                       "    return 0 if not gvm.is_locked('counter') else -1\n")
bar.add_transition(UNIQUE_DECIDER_STATE_ID, 0, "COUNTS", 0)
gvm.set_variable("counter", 0)
run(StateMachine(bar))
show("barrier:", outcome(bar), "counter", gvm.get_variable("counter"), "locked", gvm.is_locked("counter"))
