"""`rafcon.utils.constants`: RAFCON's temporary folders. `RAFCON_TEMP_PATH_BASE` is
`<temp>/rafcon-<user>` (RAFCON adds a folder per process id; rafcon-rs keeps its execution logs directly
there, see docs/compatibility.md) and exists after the import."""

import getpass
import os
import tempfile

TEMP_PATH = tempfile.gettempdir()
RAFCON_TEMP_PATH_BASE = os.path.join(TEMP_PATH, "rafcon-{0}".format(getpass.getuser()))
os.makedirs(RAFCON_TEMP_PATH_BASE, exist_ok=True)

BY_EXECUTION_TRIGGERED_OBSERVABLE_STATE_METHODS = ["state_execution_status", "_add_new_execution_history",
                                                   "clear_execution_histories"]

_storage = None


def __getattr__(name):
    # RAFCON makes this folder at import; here it is made when first asked for.
    global _storage
    if name == "RAFCON_TEMP_PATH_STORAGE":
        if _storage is None:
            _storage = tempfile.mkdtemp(dir=RAFCON_TEMP_PATH_BASE)
        return _storage
    raise AttributeError("module 'rafcon.utils.constants' has no attribute %r" % name)
