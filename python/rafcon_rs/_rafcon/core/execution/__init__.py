"""`rafcon.core.execution`: the execution engine as scripts use it."""
