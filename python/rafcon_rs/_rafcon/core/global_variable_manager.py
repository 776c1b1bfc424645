"""`rafcon.core.global_variable_manager`: the class of `gvm` (spec 4.5, docs/scripts.md)."""

from rafcon_rs import _native

GlobalVariableManager = _native.GlobalVariableManager
