"""Backward steps through a nested hierarchy: step into it and through it, then back into it, over its
children and out of it; the history and the scoped data (of the root and of the inner hierarchy) after each
step; then a stop."""
from _helpers import outcome, show, wait_for
from _nested_stepping import engine, gvm, inner, n, report, root, sm


engine.step_mode(sm.state_machine_id)
wait_for(lambda: sm.execution_histories and n("CallItem", "ROOTNB") == 1, "the root to start")
engine.step_over()
wait_for(lambda: n("ReturnItem", "ROOTNB/FIRSTX") == 1, "FIRSTX")
report("over FIRSTX")
engine.step_into()
wait_for(lambda: n("CallItem", "ROOTNB/INNERH", "CONTAINER") == 1, "into INNERH")
report("into INNERH")
engine.step_into()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH/XXXXXX") == 1, "XXXXXX")
report("into XXXXXX")
engine.step_into()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH/YYYYYY") == 1, "YYYYYY")
report("into YYYYYY")
engine.backward_step()
wait_for(lambda: n("ReturnItem", "ROOTNB/INNERH") == 0, "INNERH re-entered backwards")
report("back into INNERH")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_YYYYYY"), "YYYYYY backwards")
report("back YYYYYY")
engine.backward_step()
wait_for(lambda: gvm.variable_exist("back_XXXXXX"), "XXXXXX backwards")
report("back XXXXXX")
engine.stop()
show("join ->", engine.join(10))
show("root outcome", outcome(root), "inner outcome", outcome(inner), "LASTXX ran", gvm.variable_exist("LASTXX"))
