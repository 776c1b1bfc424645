"""`rafcon.core.states`: RAFCON's state classes. `self` in a script is an `ExecutionState` (or a
`DeciderState`), `self.parent` a `HierarchyState`, `BarrierConcurrencyState`,
`PreemptiveConcurrencyState` or `LibraryState`."""
