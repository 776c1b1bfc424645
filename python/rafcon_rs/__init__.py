"""rafcon-rs's Python side: RAFCON's script API (`self`, `gvm`, the `rafcon.*` modules scripts import) on
rafcon-rs's Rust model and engine.

The `rafcon` binary embeds these files; `rafcon_rs._importer` makes `import rafcon...` resolve to the module
tree under `_rafcon/`, whether or not the real RAFCON is installed, so that the classes a script imports are
the classes `self` and `self.parent` are instances of (docs/scripts.md). `_native` is the Rust part.
"""

__version__ = "0.1.0"
