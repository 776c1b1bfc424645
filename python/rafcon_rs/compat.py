"""`import rafcon_rs.compat`, placed before any `rafcon` import, makes RAFCON's own module names resolve to
rafcon-rs: `rafcon.core.states.*`, `rafcon.core.state_machine`, `rafcon.core.storage.storage`,
`rafcon.core.singleton`, `rafcon.core.start`, `rafcon.core.config`, `rafcon.utils.log`, the execution
history, ... — the same classes a script's `self` and `self.parent` are instances of (docs/python.md lists
what is there). A RAFCON module rafcon-rs does not provide raises `ModuleNotFoundError` naming it;
`rafcon.gui.*` (RAFCON's GTK GUI) says there is none.

RAFCON's logging configuration (its `logging.conf`, or `RAFCON_LOGGING_CONF`) is applied when the program
first imports a RAFCON module, as RAFCON does. Importing RAFCON's modules before this one is refused with an
`ImportError` (their objects would be of other classes)."""

import rafcon_rs  # noqa: F401  (installs the import hook)
from rafcon_rs import _logging

_logging.COMPAT = True
import rafcon  # noqa: F401,E402  (from here on: rafcon-rs's)

if "rafcon.utils.log" in __import__("sys").modules and not _logging.COMMAND:
    # imported before by rafcon_rs itself (a run of the native API): RAFCON's configuration now
    _logging.configure_like_rafcon()
