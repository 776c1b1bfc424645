"""rafcon-rs's Python side: RAFCON's script API (`self`, `gvm`, the `rafcon.*` modules scripts import) on
rafcon-rs's Rust model and engine.

The `rafcon` binary embeds these files; `rafcon_rs._importer` makes `import rafcon...` resolve to the module
tree under `_rafcon/`, whether or not the real RAFCON is installed, so that the classes a script imports are
the classes `self` and `self.parent` are instances of (docs/scripts.md). `_native` is the Rust part.
"""

__version__ = "0.1.0"


def ask_dialog(title, text, options, entry=None, checkboxes=()):
    """Asks the operator a question for the state running on this thread (the generic dialog libraries): on
    the terminal of `rafcon run`, in the GUI of `rafcon serve`, or closed unanswered with a warning when no one
    can answer. Waits without the GIL. Returns None if the state was preempted, else a dict
    `{"option": index of the chosen option or None (closed), "text": the entry's text or None,
    "checked": [bool per checkbox]}`."""
    from rafcon_rs import _native
    return _native.ask_dialog(title, text, options, entry, list(checkboxes))
