"""rafcon.utils.log: get_logger and its levels (what they print is not compared); rafcon.gui is not there (an
ImportError)."""
from rafcon.utils import log

from _helpers import show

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
