"""rafcon.utils.log: get_logger and its levels (what they print is not compared); rafcon.gui is not there (an
ImportError), neither for the program nor for a state's script."""
from rafcon.core.states.execution_state import ExecutionState
from rafcon.core.state_machine import StateMachine
from rafcon.utils import log

from _helpers import outcome, run, setup, show

logger = log.get_logger("compat.program")
show("logger", type(logger).__name__, logger.name)
for level in ("verbose", "debug", "info", "warning", "error"):
    show("has", level, callable(getattr(logger, level, None)))
logger.info("an info line")
logger.verbose("a verbose line")
show("VERBOSE level", log.logging.getLevelName("VERBOSE"))
try:
    import rafcon.gui.singleton  # noqa: F401
    show("rafcon.gui imported")
except ImportError as e:
    show("import rafcon.gui.singleton: ImportError", isinstance(e, ImportError))
try:
    from rafcon.gui.models.state_machine import StateMachineModel  # noqa: F401
    show("gui model imported")
except ImportError:
    show("from rafcon.gui.models...: ImportError")

setup()
s = ExecutionState("gui user", state_id="GUIUSE")
s.add_output_data_port("import_error", "bool", False)
s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                 "    try:\n"
                 "        import rafcon.gui.singleton\n"
                 "    except ImportError:\n"
                 "        outputs['import_error'] = True\n"
                 "    return 0\n")
sm = StateMachine(s)
run(sm)
show("script: outcome", outcome(s), "ImportError", s.output_data["import_error"])
