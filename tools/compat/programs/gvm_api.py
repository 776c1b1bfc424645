"""The global variable manager from outside a run and from scripts: set/get, defaults, types, locking,
per-reference values, keys, deletion; errors by class name."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine

import rafcon.core.singleton as core
from _helpers import fmt, result, run, setup, show, try_call

setup()
gvm = core.global_variable_manager
gvm.set_variable("speed", 1.5)
gvm.set_variable("names", ["a", "b"])
gvm.set_variable("typed", 3, data_type=int)
show("get", gvm.get_variable("speed"), fmt(gvm.get_variable("names")), gvm.get_variable("typed"))
show("default for missing", gvm.get_variable("missing", default="dflt"))
try_call("get missing without default", gvm.get_variable, "missing")
show("exist", gvm.variable_exist("speed"), gvm.variable_exist("missing"))
show("keys", sorted(gvm.get_all_keys()), "starting with 'n'", gvm.get_all_keys_starting_with("n"))
show("data type", gvm.get_data_type("typed").__name__, "representation", gvm.get_representation("names"))
try_call("set wrong type for typed", gvm.set_variable, "typed", "text")
show("typed still", gvm.get_variable("typed"))
names = gvm.get_variable("names")
names.append("c")
show("a copy is returned:", fmt(gvm.get_variable("names")))
ref = [1]
gvm.set_variable("ref", ref, per_reference=True)
show("per reference is the object", gvm.get_variable("ref", per_reference=True) is ref)
try_call("per reference of a by-value variable", gvm.get_variable, "names", per_reference=True)
key = gvm.lock_variable("speed")
show("locked", gvm.is_locked("speed"), "access key is", type(key).__name__)
try_call("set locked with a wrong key", gvm.set_variable, "speed", 2.0, access_key="wrong")
gvm.set_locked_variable("speed", key, 2.5)
show("locked value", gvm.get_locked_variable("speed", key))
show("unlock", gvm.unlock_variable("speed", key), "locked", gvm.is_locked("speed"))
gvm.delete_variable("names")
show("deleted", gvm.variable_exist("names"))
try_call("delete missing", gvm.delete_variable, "names")
s = ExecutionState("script side", state_id="SCRIPT")
s.add_output_data_port("seen", "list")
s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    seen = [gvm.get_variable('speed'), gvm.variable_exist('names'), gvm.get_variable('nope', default=0)]\n"
                 "    gvm.set_variable('from_script', {'k': 1})\n"
                 "    try:\n"
                 "        gvm.get_variable('nope')\n"
                 "    except Exception as e:\n"
                 "        seen.append(type(e).__name__)\n"
                 "    outputs['seen'] = seen\n"
                 "    return 0\n")
sm = StateMachine(s)
run(sm)
result(sm)
show("from script", fmt(gvm.get_variable("from_script")))
