"""RAFCON's module tree as rafcon-rs offers it to scripts: the parts of RAFCON's API that `script.py`
files use (docs/scripts.md lists them). Importing a module of RAFCON that is not here raises
`ModuleNotFoundError` naming it."""

# The RAFCON version whose file format and script API rafcon-rs implements.
__version__ = "2.4.0"
