"""`rafcon.core.states.hierarchy_state`: `HierarchyState`."""

from rafcon.core.states.container_state import ContainerState


class HierarchyState(ContainerState):
    __slots__ = ()
    _kind = "HierarchyState"
