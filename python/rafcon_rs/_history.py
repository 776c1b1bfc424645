"""RAFCON's in-memory execution history (`rafcon.core.execution`) made from rafcon-rs's records of a run:
each record becomes a `StateMachineStartItem`, `CallItem`, `ReturnItem` or `ConcurrencyItem`, linked as
RAFCON links them, a concurrency state's branches in its item's `execution_histories` (records a backward
step took back are left out, as RAFCON pops them)."""

from rafcon.core.execution import execution_history_items as items
from rafcon.core.id_generator import experiment_id


def _run_id(activation):
    return experiment_id + ".run_id." + "%020d" % activation


def items_of(execution, machine, root_history):
    """The items of the root branch of `execution`'s run of `machine`; the branches hang below their
    concurrency items."""
    from rafcon.core.state_elements.logical_port import Outcome
    records = execution.history()
    made = {}
    branch_of = {}
    histories = {None: []}
    concurrency_branches = {}
    states = {}
    for (rid, item_type, call_type, path, state_type, activation, timestamp, (data, scoped), outcome, prev, branches,
         undone) in records:
        if undone:
            continue
        if item_type == "StateMachineStartItem":
            item = items.StateMachineStartItem(machine, _run_id(activation), timestamp)
        else:
            state = states.get(path)
            if state is None:
                state = states[path] = machine.get_state_by_path(path)
            call = items.CallType[call_type]
            if item_type == "CallItem":
                item = items.CallItem(state, call, scoped, dict(data), _run_id(activation), timestamp, path)
            elif item_type == "ReturnItem":
                o = None if outcome is None else Outcome._of(state, outcome[0], outcome[1])
                item = items.ReturnItem(state, call, scoped, dict(data), _run_id(activation), o, timestamp, path)
            else:
                # RAFCON: a branch per child in the order of `states`, the barrier's decider too (its branch stays
                # empty: the decider runs after the branches, outside the history)
                order = list(state.states) if state is not None else []
                if any(child not in order for child, _ in branches):
                    order = [child for child, _ in branches]
                item = items.ConcurrencyItem(state, len(order), _run_id(activation), None, timestamp, path)
                concurrency_branches[rid] = {first: order.index(child) for child, first in branches}
        made[rid] = item
        # which branch (history list) the record belongs to
        if prev is None or prev not in made:
            branch = None
        elif prev in concurrency_branches and rid in concurrency_branches[prev]:
            branch = (prev, concurrency_branches[prev][rid])
        else:
            branch = branch_of[prev]
        branch_of[rid] = branch
        if prev is not None and prev in made:
            item.prev = made[prev]
            if branch == branch_of[prev]:
                made[prev].next = item
        if branch is None:
            histories[None].append(item)
        else:
            c, i = branch
            made[c].execution_histories[i]._history_items.append(item)
    return histories[None]
