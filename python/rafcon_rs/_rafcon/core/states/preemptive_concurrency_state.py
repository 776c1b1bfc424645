"""`rafcon.core.states.preemptive_concurrency_state`: `PreemptiveConcurrencyState`."""

from rafcon.core.states.concurrency_state import ConcurrencyState


class PreemptiveConcurrencyState(ConcurrencyState):
    __slots__ = ()
    _kind = "PreemptiveConcurrencyState"
