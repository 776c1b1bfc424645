"""rafcon-rs in Python: RAFCON's state machines loaded, checked, built, edited, saved and run by rafcon-rs's
Rust model and engine (docs/python.md), and RAFCON's own API on top of them (`import rafcon_rs.compat`).

The `rafcon` binary embeds these files for its scripts; the pip package installs them with the extension
module `rafcon_rs._native`. Either way `rafcon_rs._importer` makes `import rafcon...` resolve to the module
tree under `_rafcon/`, whether or not the real RAFCON is installed, so that the classes a script or program
imports are the classes `self` and `self.parent` are instances of (docs/scripts.md): one object model.
"""

import os as _os

from rafcon_rs import _native

__version__ = "0.1.0"

if not _native.EMBEDDED:
    from rafcon_rs import _importer as _importer_module

    _importer_module.install_from_files(_os.path.dirname(_os.path.dirname(_os.path.abspath(__file__))))


def _package_libraries():
    """The folder of the libraries rafcon-rs ships (it holds `generic`): `rafcon_rs/libraries` of the package
    (the repository's `libraries/` links to it), else the source tree's `libraries/`; `None` if neither exists."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    for folder in (_os.path.join(here, "libraries"), _os.path.join(here, "..", "..", "libraries")):
        if _os.path.isdir(_os.path.join(folder, "generic")):
            return _os.path.realpath(folder)
    return None


if not _native.EMBEDDED and not _os.environ.get("RAFCON_LIB_PATH") and _package_libraries():
    # RAFCON's start-up sets it to its libraries; rafcon-rs's hold the same `generic` interface.
    _os.environ["RAFCON_LIB_PATH"] = _package_libraries()

from rafcon_rs._api import (  # noqa: E402
    Diagnostic, Execution, LoadError, RunResult, global_variables, load, new, set_library_paths,
)

# An edit the model's rules refuse raises ValueError (RAFCON's class), its `rule` attribute naming the rule.
RuleViolation = ValueError


def __getattr__(name):
    # RAFCON's classes, from rafcon_rs directly: rafcon_rs.ExecutionState, rafcon_rs.StateMachine, ...
    import importlib
    places = {
        "State": "rafcon.core.states.state",
        "ContainerState": "rafcon.core.states.container_state",
        "ExecutionState": "rafcon.core.states.execution_state",
        "HierarchyState": "rafcon.core.states.hierarchy_state",
        "BarrierConcurrencyState": "rafcon.core.states.barrier_concurrency_state",
        "PreemptiveConcurrencyState": "rafcon.core.states.preemptive_concurrency_state",
        "LibraryState": "rafcon.core.states.library_state",
        "StateMachine": "rafcon.core.state_machine",
        "Outcome": "rafcon.core.state_elements.logical_port",
        "InputDataPort": "rafcon.core.state_elements.data_port",
        "OutputDataPort": "rafcon.core.state_elements.data_port",
        "ScopedVariable": "rafcon.core.state_elements.scope",
    }
    if name in places:
        return getattr(importlib.import_module(places[name]), name)
    raise AttributeError("module 'rafcon_rs' has no attribute %r" % name)


def ask_dialog(title, text, options, entry=None, checkboxes=()):
    """Asks the operator a question for the state running on this thread (the generic dialog libraries): on
    the terminal of `rafcon run`, in the GUI of `rafcon serve`, or closed unanswered with a warning when no one
    can answer. Waits without the GIL. Returns None if the state was preempted, else a dict
    `{"option": index of the chosen option or None (closed), "text": the entry's text or None,
    "checked": [bool per checkbox]}`."""
    from rafcon_rs import _native
    return _native.ask_dialog(title, text, options, entry, list(checkboxes))
