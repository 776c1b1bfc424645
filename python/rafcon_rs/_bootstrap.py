"""Set-up of Python for the script host, run once when the first script host is made: RAFCON's VERBOSE
level and the state classes imported; for the `rafcon` command (the binary, or the Python package's command)
also log records and `print` forwarded to the engine's log (tagged with the state running in the thread), a
venv of another Python installation on the path (binary only), and the interpreter's own objects kept out of
garbage collection. A program using the package's API keeps its own `sys.stdout` and logging."""

import gc
import logging
import sys

from rafcon_rs import _logging, _native


class EngineHandler(logging.Handler):
    """Forwards log records to the engine, tagged with the state running in the emitting thread."""

    def emit(self, record):
        try:
            msg = self.format(record)
        except Exception:
            msg = str(record.msg)
        _native.emit_log(record.levelno, record.name, msg)


def setup(site_packages=None, isolated=False, command=True):
    """`site_packages`: a venv's folder to import from (a venv of another installation of this Python
    version); `isolated`: without the embedded interpreter's own site-packages (the venv's
    include-system-site-packages = false); `command`: the `rafcon` command runs in this process."""
    _logging.COMMAND = command
    if not command:
        _logging.add_verbose_level()
        import rafcon_rs._objects  # noqa: F401
        return
    if site_packages:
        import site
        if isolated:
            own = set(site.getsitepackages() + [site.getusersitepackages()])
            sys.path[:] = [p for p in sys.path if p not in own]
        site.addsitedir(site_packages)
    _logging.add_verbose_level()
    handler = EngineHandler()
    handler.setFormatter(logging.Formatter("%(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    if root.level == logging.NOTSET or root.level > logging.WARNING:
        root.setLevel(logging.WARNING)
    logging.getLogger("rafcon").setLevel(_logging.VERBOSE)
    logging.captureWarnings(True)
    sys.stdout = _native.OutStream(False)
    sys.stderr = _native.OutStream(True)
    # The classes of the script objects (and with them the rafcon modules scripts import most).
    import rafcon_rs._objects  # noqa: F401
    # The interpreter's own objects live as long as the process: keep them out of every future collection.
    gc.freeze()
