"""The import hook that makes `rafcon` and its submodules resolve to rafcon-rs's own module tree
(`rafcon_rs/_rafcon/...`): from the sources the binary embeds (`rafcon_rs.*` too), or from the files of the
installed package.

It sits first on `sys.meta_path`: `import rafcon.core.states.execution_state` gets our module even if the
real RAFCON is installed in the same environment (one object model: the classes scripts and programs import
are the classes of `self`). A RAFCON module we do not provide raises `ModuleNotFoundError` naming it;
`rafcon.gui.*` says that rafcon-rs has no GTK GUI.

The binary executes this file before any import system hook exists and calls `install(lookup, origin)`:
`lookup` maps a file path inside the package tree (`rafcon_rs/_rafcon/core/state_machine.py`) to its text,
or `None`. The installed package calls `install_from_files(folder)` (the folder holding `rafcon_rs`).
"""

import importlib.abc
import importlib.machinery
import importlib.util
import os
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


def _asked_for(fullname):
    """The module an import statement asked for while its package `fullname` is being found: for `import
    rafcon.gui.singleton` the finder is asked for `rafcon.gui` first; the error should name the module the
    program wrote. Read from the import system's frames; `fullname` where they do not say."""
    asked = fullname
    try:
        frame = sys._getframe(1)
    except (AttributeError, ValueError):
        return asked
    while frame is not None:
        if frame.f_code.co_name == "_find_and_load":
            name = frame.f_locals.get("name")
            if isinstance(name, str) and name.startswith(asked + "."):
                asked = name
        frame = frame.f_back
    return asked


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
    """Finds `rafcon.*` (and, embedded, `rafcon_rs.*`) in the embedded sources or the package's files."""

    def __init__(self, lookup, origin, files=False):
        self.lookup = lookup
        self.origin = origin  # shown as the folder of the files in tracebacks
        self.files = files  # `origin` is the folder of the installed files

    def find_spec(self, fullname, path=None, target=None):
        top = fullname.partition(".")[0]
        if top not in ("rafcon", "rafcon_rs"):
            return None
        if fullname == "rafcon_rs._native":
            return None  # the Rust module: registered in sys.modules by the binary, or the extension
        if self.files and top == "rafcon_rs" and not fullname.startswith("rafcon_rs._rafcon"):
            return None  # the installed package, imported as any package
        if fullname == "rafcon.gui" or fullname.startswith("rafcon.gui."):
            asked = _asked_for(fullname)
            raise ModuleNotFoundError("No module named %r: %s" % (asked, GUI_HINT), name=asked)
        if fullname == "rafcon_rs._rafcon" or fullname.startswith("rafcon_rs._rafcon."):
            raise ModuleNotFoundError("No module named %r: import %r instead" % (
                fullname, "rafcon" + fullname[len("rafcon_rs._rafcon"):]), name=fullname)
        for rel, is_package in _candidates(fullname):
            if self.files:
                filename = os.path.join(self.origin, *rel.split("/"))
                if os.path.isfile(filename):
                    loader = importlib.machinery.SourceFileLoader(fullname, filename)
                    return importlib.util.spec_from_file_location(
                        fullname, filename, loader=loader,
                        submodule_search_locations=[os.path.dirname(filename)] if is_package else None)
                continue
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
    """Puts the finder over the embedded sources first on `sys.meta_path` and forgets RAFCON modules imported
    before (from elsewhere)."""
    _install(RafconFinder(lookup, origin))


def install_from_files(folder):
    """Puts the finder over the installed package's files (`folder` holds `rafcon_rs`) first on
    `sys.meta_path`. Once RAFCON's own modules were imported, their objects exist: that is refused."""
    for f in sys.meta_path:
        if type(f).__name__ == "RafconFinder":
            return
    imported = sorted(n for n in sys.modules if n == "rafcon" or n.startswith("rafcon."))
    if imported:
        raise ImportError("rafcon-rs must be imported before RAFCON's own modules (%s was imported already from %s): "
                          "put `import rafcon_rs.compat` first" % (imported[0], getattr(sys.modules[imported[0]],
                                                                                       "__file__", "?")))
    _install(RafconFinder(None, folder, files=True))


def _install(finder):
    for f in list(sys.meta_path):
        if isinstance(f, RafconFinder) or type(f).__name__ == "RafconFinder":
            sys.meta_path.remove(f)
    sys.meta_path.insert(0, finder)
    for name in list(sys.modules):
        if name == "rafcon" or name.startswith("rafcon."):
            del sys.modules[name]
