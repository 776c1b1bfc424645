"""`import rafcon_rs.compat`, placed before any `rafcon` import, makes RAFCON's own module names resolve to
rafcon-rs: `rafcon.core.states.*`, `rafcon.core.state_machine`, `rafcon.core.storage.storage`,
`rafcon.core.singleton`, `rafcon.core.start`, `rafcon.core.config`, `rafcon.utils.log`, the execution
history, ... — the same classes a script's `self` and `self.parent` are instances of (docs/python.md lists
what is there). A RAFCON module rafcon-rs does not provide raises `ModuleNotFoundError` naming it;
`rafcon.gui.*` (RAFCON's GTK GUI) says there is none.

Importing RAFCON's modules before this one is refused with an `ImportError` (their objects would be of other
classes)."""

import rafcon_rs  # noqa: F401  (installs the import hook)
import rafcon  # noqa: F401,E402  (from here on: rafcon-rs's)
