"""`rafcon.core.states.concurrency_state`: `ConcurrencyState`, the base of the barrier and preemptive
concurrency states."""

from rafcon.core.states.container_state import ContainerState


class ConcurrencyState(ContainerState):
    __slots__ = ()
