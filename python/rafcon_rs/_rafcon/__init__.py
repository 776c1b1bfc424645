"""RAFCON's module tree as rafcon-rs offers it to scripts and programs: RAFCON's core API (docs/python.md and
docs/scripts.md list what is there). Importing a module of RAFCON that is not here raises
`ModuleNotFoundError` naming it; `rafcon.gui.*` says that rafcon-rs has no GTK GUI."""

# The RAFCON version whose API rafcon-rs implements (written as `used_rafcon_version` by
# `storage.save_state_machine_to_path`, as RAFCON 2.5.2 writes it).
__version__ = "2.5.2"
