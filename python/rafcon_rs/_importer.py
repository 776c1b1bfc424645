"""The import hook that makes `rafcon` and its submodules resolve to rafcon-rs's own module tree
(`rafcon_rs/_rafcon/...`) and `rafcon_rs.*` to this package, from the sources the binary embeds.

It sits first on `sys.meta_path`: a script's `import rafcon.core.states.execution_state` gets our module
even if the real RAFCON is installed in the same environment (one object model: the classes scripts import
are the classes of `self`). A RAFCON module we do not provide raises `ModuleNotFoundError` naming it.

This file is executed by the binary before any import system hook exists, with `lookup` given: a function
from a file path inside the package (`rafcon_rs/_rafcon/core/state_machine.py`) to its text, or `None`.
"""

import importlib.abc
import importlib.machinery
import sys

GUI_HINT = ("rafcon-rs has no GTK GUI (rafcon.gui is RAFCON's GTK editor): scripts that open dialogs need "
            "RAFCON itself; `rafcon serve` is rafcon-rs's browser GUI")


def _candidates(fullname):
    """The package-relative files that may hold module `fullname`, as (path, is_package)."""
    if fullname == "rafcon" or fullname.startswith("rafcon."):
        rel = "rafcon_rs/_rafcon/" + "/".join(fullname.split(".")[1:])
    else:
        rel = fullname.replace(".", "/")
    rel = rel.rstrip("/")
    return [(rel + "/__init__.py", True), (rel + ".py", False)]


class EmbeddedLoader(importlib.abc.InspectLoader):
    def __init__(self, path, source, is_package):
        self.path = path
        self.source = source
        self.package = is_package

    def is_package(self, fullname):
        return self.package

    def get_source(self, fullname):
        return self.source

    def get_filename(self, fullname):
        return self.path

    def get_code(self, fullname):
        return compile(self.source, self.path, "exec", dont_inherit=True)

    def exec_module(self, module):
        exec(self.get_code(module.__name__), module.__dict__)


class RafconFinder(importlib.abc.MetaPathFinder):
    """Finds `rafcon.*` and `rafcon_rs.*` in the embedded sources."""

    def __init__(self, lookup, origin):
        self.lookup = lookup
        self.origin = origin  # shown as the folder of the files in tracebacks

    def find_spec(self, fullname, path=None, target=None):
        top = fullname.partition(".")[0]
        if top not in ("rafcon", "rafcon_rs"):
            return None
        if fullname == "rafcon_rs._native":
            return None  # the Rust module, registered in sys.modules by the binary
        if fullname == "rafcon.gui" or fullname.startswith("rafcon.gui."):
            raise ModuleNotFoundError("No module named %r: %s" % (fullname, GUI_HINT), name=fullname)
        if fullname == "rafcon_rs._rafcon" or fullname.startswith("rafcon_rs._rafcon."):
            raise ModuleNotFoundError("No module named %r: import %r instead" % (
                fullname, "rafcon" + fullname[len("rafcon_rs._rafcon"):]), name=fullname)
        for rel, is_package in _candidates(fullname):
            source = self.lookup(rel)
            if source is not None:
                filename = self.origin + "/" + rel
                loader = EmbeddedLoader(filename, source, is_package)
                spec = importlib.machinery.ModuleSpec(fullname, loader, origin=filename, is_package=is_package)
                spec.has_location = True
                if is_package:
                    spec.submodule_search_locations = []
                return spec
        if top == "rafcon":
            raise ModuleNotFoundError(
                "No module named %r: rafcon-rs does not provide this module of RAFCON's API (the modules scripts "
                "can import are listed in docs/scripts.md)" % fullname, name=fullname)
        return None


def install(lookup, origin="<rafcon-rs>"):
    """Puts the finder first on `sys.meta_path` and forgets RAFCON modules imported before (from elsewhere)."""
    for f in list(sys.meta_path):
        if isinstance(f, RafconFinder) or type(f).__name__ == "RafconFinder":
            sys.meta_path.remove(f)
    sys.meta_path.insert(0, RafconFinder(lookup, origin))
    for name in list(sys.modules):
        if name == "rafcon" or name.startswith("rafcon."):
            del sys.modules[name]
