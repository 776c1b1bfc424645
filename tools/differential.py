#!/usr/bin/env python3
"""Differential test against the real RAFCON: random machines made with RAFCON's own API, run by RAFCON and by
`rafcon run`, must end the same (root outcome, root outputs, global variables, number of states executed), and
`rafcon save` must write RAFCON's files back byte for byte.

Needs RAFCON's core (`../shared/bench/install_rafcon.sh`); run it with that environment's Python:

    ../.venv-rafcon/bin/python tools/differential.py --count 200 [--seed 1] [--rafcon target/release/rafcon]

With `--compat-python VENV/bin/python` (a venv with rafcon-rs's package) the generator and each run also go
through `import rafcon_rs.compat` (issue #13): both generators must save the same files, and the runs be alike.

Machines that differ are kept in --out (default: a temporary folder) and listed with both results. The machines
are deterministic: hierarchies with forward transitions only (every ordinary outcome connected, errors and
unknown return values on purpose), barrier states whose decider sums its children, preemptive states in
which exactly one branch finishes at once while the others wait to be preempted, and library states (three
generated library machines, mounted as `difflib`) with runtime values; preemption handlers behind `-2`
outcomes; `$name` input defaults that read the run counters the scripts keep in global variables; values of
every type passed on as `object` to states that expect another type (RAFCON only logs the mismatch), their
repr kept in global variables; what scripts see (`script_case`): states recording
`get_previously_executed_state()` and its `final_outcome` as first children, in sequences, in preemptive and
barrier states and as their decider, error handlers routing on the outcome of the state before, unhashable and
unknown return values, states without output ports writing `outputs` (a hand-set `error` too), and machines
that are one root execution state writing keys that are no port; data flows RAFCON's loader keeps unchecked
(from or to states and ports that do not exist, into a container's output from a state that is no child: a
KeyError) and several flows into one port, listed in random order, from producers that sometimes hand on None.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
# RAFCON's own logging is not what is compared: its quiet configuration from the shared bench
QUIET = os.path.join(HERE, "..", "..", "shared", "bench", "rafcon_logging_quiet.json")
if os.path.exists(QUIET):
    os.environ.setdefault("RAFCON_LOGGING_CONF", QUIET)

# ------------------------------------------------------------------------------------------------ generation


LIBRARY_ROOT = "difflib"
# Seconds RAFCON gets to run one machine. It can hang on its own race (a state that starts after its container
# was preempted misses the preemption, docs/compatibility.md): such a machine is reported and skipped.
RAFCON_PATIENCE = 20


class Gen:
    def __init__(self, rng, libraries=()):
        self.rng = rng
        self.n = 0
        # names of the library machines under LIBRARY_ROOT that library states may use
        self.libraries = list(libraries)
        # names of the execution states made so far (their run counters are global variables `c_<name>`)
        self.names = []
        # the random source of the data-flow cases (broken flows, fan-in with None); None: no such cases
        self.data_rng = None

    def sid(self):
        self.n += 1
        return "S%05d" % self.n

    def new(self, cls, prefix, x_default):
        """A new state of `cls` with the ports every generated state has: input `x`, output `y` (both int)."""
        sid = self.sid()
        s = cls(prefix + sid, state_id=sid)
        s.add_input_data_port("x", "int", x_default)
        s.add_output_data_port("y", "int", 0)
        return s

    def execution(self, kind="plain"):
        from rafcon.core.states.execution_state import ExecutionState

        r = self.rng
        sid = self.sid()
        s = ExecutionState("e" + sid, state_id=sid)
        # a `$name` default reads a global variable (spec 4.5), maybe one no state has set yet
        default = "$c_" + r.choice(self.names) if self.names and r.random() < 0.2 else r.randint(-3, 9)
        s.add_input_data_port("x", "int", default)
        self.names.append(s.name)
        s.add_output_data_port("y", "int", r.randint(0, 5))
        extra = r.randint(0, 2)
        for i in range(extra):
            s.add_outcome("o%d" % (i + 1))
        k, c = r.randint(-2, 3), r.randint(-5, 5)
        lines = [
            "def execute(self, inputs, outputs, gvm):",
            "    key = 'c_' + self.name",
            "    gvm.set_variable(key, (gvm.get_variable(key) if gvm.variable_exists(key) else 0) + 1)",
        ]
        if kind == "plain" and r.random() < 0.6:
            # a value of some type passed on as `object`: the next state may expect another type (only logged)
            t, default = r.choice([("float", 1.5), ("str", "s"), ("list", [1, "a"]), ("dict", {1: 2}),
                                   ("tuple", (1, 2)), ("bool", True), ("int", 7)])
            s.add_input_data_port("v", t, default)
            s.add_output_data_port("w", "object", None)
            expr = r.choice(["inputs['v']", "[inputs['v']]", "str(inputs['v'])", "(inputs['v'], 1)",
                             "{1: inputs['v'], 'k': None}", "None", "2.5 * len(str(inputs['v']))"])
            lines += ["    gvm.set_variable('v_' + self.name, repr(inputs['v']))", "    outputs['w'] = " + expr]
        if kind == "waits":
            lines += ["    self.preemptive_wait()", "    return 0"]
        elif kind in ("fast", "first"):
            if kind == "first":
                # RAFCON misses a preemption of a state that starts after it (it clears the flag when it starts):
                # the first branch finishes once its siblings wait
                lines.append("    self.wait_for_interruption(0.3)")
            lines += ["    outputs['y'] = inputs['x'] + %d" % c, "    return 0"]
        else:
            lines.append("    x = inputs['x'] if inputs['x'] is not None else 0")
            if r.random() < 0.7:
                lines.append("    outputs['y'] = x * %d + %d" % (k, c))
            choice = r.random()
            if choice < 0.08:
                lines.append("    raise ValueError('planned failure %d' % x)")
            elif choice < 0.12:
                lines.append("    return 'no such outcome'")
            elif choice < 0.16:
                lines.append("    return None")
            elif extra and choice < 0.6:
                lines.append("    return x %% %d" % (extra + 1))
            elif extra:
                lines.append("    return 'o1' if x % 2 else 'success'")
            else:
                lines.append("    return 0")
        s.script_text = "\n".join(lines) + "\n"
        return s

    def container(self, depth):
        r = self.rng
        roll = r.random()
        if depth >= 3 or roll < 0.6:
            return self.hierarchy(depth)
        if roll < 0.8:
            return self.barrier(depth)
        return self.preemptive()

    def child(self, depth):
        if self.rng.random() < 0.1:
            return self.script_case()  # what scripts see (script_case and below)
        if depth < 3 and self.rng.random() < 0.35:
            return self.container(depth + 1)
        if self.libraries and self.rng.random() < 0.15:
            return self.library()
        return self.execution()

    def library(self):
        """A library state using one of the library machines, its input sometimes set by a runtime value."""
        from rafcon.core.states.library_state import LibraryState

        r = self.rng
        sid = self.sid()
        lib = LibraryState(LIBRARY_ROOT, r.choice(self.libraries), name="l" + sid, state_id=sid)
        x = x_of(lib)
        if r.random() < 0.6:
            lib.input_data_port_runtime_values[x] = r.randint(-4, 9)
            lib.use_runtime_value_input_data_ports[x] = r.random() < 0.7
        return lib

    def hierarchy(self, depth):
        from rafcon.core.states.hierarchy_state import HierarchyState

        r = self.rng
        h = self.new(HierarchyState, "h", r.randint(0, 4))
        acc = h.add_scoped_variable("acc", "int", r.randint(0, 3))
        kids = [self.child(depth) for _ in range(r.randint(2, 5))]
        for k in kids:
            h.add_state(k)
        h.set_start_state(kids[0])
        xin = x_of(h)
        yout = y_of(h)
        for i, k in enumerate(kids):
            kx = x_of(k)
            ky = y_of(k)
            # inputs from the container, the scoped variable or an earlier sibling
            src = r.random()
            if src < 0.15:
                pass  # the input's default
            elif i > 0 and src < 0.5:
                p = kids[r.randrange(i)]
                h.add_data_flow(p.state_id, y_of(p), k.state_id, kx)
            elif src < 0.75:
                h.add_data_flow(h.state_id, acc, k.state_id, kx)
            else:
                h.add_data_flow(h.state_id, xin, k.state_id, kx)
            if r.random() < 0.4:
                h.add_data_flow(k.state_id, ky, h.state_id, acc)
            # typed values from an earlier sibling's `w`
            v = [q.data_port_id for q in getattr(k, "input_data_ports", {}).values() if q.name == "v"]
            senders = [(p, q.data_port_id) for p in kids[:i] for q in getattr(p, "output_data_ports", {}).values()
                       if q.name == "w"]
            if v and senders and r.random() < 0.7:
                p, w = r.choice(senders)
                h.add_data_flow(p.state_id, w, k.state_id, v[0])
            # forward transitions only; every ordinary outcome connected
            for oid in sorted(k.outcomes):
                if oid == -2:
                    continue
                if oid == -1 and r.random() < 0.5:
                    continue  # unconnected: propagates up
                later = kids[i + 1:]
                if later and r.random() < 0.85:
                    h.add_transition(k.state_id, oid, r.choice(later).state_id, None)
                else:
                    h.add_transition(k.state_id, oid, h.state_id, r.choice([0, 0, 0, -1]))
        last = kids[-1]
        src = r.choice([(last.state_id, y_of(last)), (h.state_id, acc)])
        h.add_data_flow(src[0], src[1], h.state_id, yout)
        if self.data_rng:
            self.fan_in(h, kids)
            self.broken_data_flows(h, kids)
        return h

    def barrier(self, depth):
        from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID

        r = self.rng
        b = self.new(BarrierConcurrencyState, "b", r.randint(0, 4))
        xin = x_of(b)
        yout = y_of(b)
        decider = b.states[UNIQUE_DECIDER_STATE_ID]
        kids = [self.execution() if r.random() < 0.8 or depth >= 3 else self.hierarchy(depth + 1) for _ in range(r.randint(1, 3))]
        names = []
        for i, k in enumerate(kids):
            b.add_state(k)
            b.add_data_flow(b.state_id, xin, k.state_id, x_of(k))
            port = decider.add_input_data_port("in%d" % i, "int", 0)
            b.add_data_flow(k.state_id, y_of(k), decider.state_id, port)
            names.append(k.name)
        dy = decider.add_output_data_port("sum", "int", 0)
        decider.add_outcome("failed", 1)
        decider.script_text = "\n".join([
            "def execute(self, inputs, outputs, gvm):",
            "    outputs['sum'] = sum(v for v in inputs.values() if isinstance(v, int))",
            "    errors = [n for n in %r if self.get_errors_for_state_name(n) is not None]" % names,
            "    gvm.set_variable('d_' + self.parent.name, [self.get_outcome_for_state_name(n).name for n in %r])" % names,
            "    return 1 if errors else 0",
        ]) + "\n"
        b.add_data_flow(decider.state_id, dy, b.state_id, yout)
        b.add_transition(decider.state_id, 0, b.state_id, 0)
        b.add_transition(decider.state_id, 1, b.state_id, r.choice([0, -1]))
        if self.data_rng:
            self.broken_data_flows(b, kids)
        return b

    def preemptive(self):
        from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState

        r = self.rng
        p = self.new(PreemptiveConcurrencyState, "p", r.randint(0, 4))
        xin = x_of(p)
        fast = self.execution("first")
        p.add_state(fast)
        p.add_data_flow(p.state_id, xin, fast.state_id, x_of(fast))
        p.add_data_flow(fast.state_id, y_of(fast), p.state_id, y_of(p))
        p.add_transition(fast.state_id, 0, p.state_id, 0)
        for _ in range(r.randint(1, 3)):
            p.add_state(self.handling() if r.random() < 0.5 else self.execution("waits"))
        return p

    def handling(self):
        """A hierarchy whose child waits to be preempted, with a preemption handler behind its `-2` outcome."""
        from rafcon.core.states.hierarchy_state import HierarchyState

        r = self.rng
        h = self.new(HierarchyState, "h", 0)
        w = self.execution("waits")
        handler = self.execution("fast")
        h.add_state(w)
        h.add_state(handler)
        h.set_start_state(w)
        h.add_transition(w.state_id, 0, h.state_id, 0)
        h.add_transition(w.state_id, -2, handler.state_id, None)
        h.add_transition(handler.state_id, 0, h.state_id, r.choice([0, -2]))
        if r.random() < 0.5:
            second = self.execution("fast")
            h.add_state(second)
            h.add_transition(handler.state_id, -2, second.state_id, None)
            h.add_transition(second.state_id, 0, h.state_id, -2)
        return h


    # -------------------------------------------------------------------------------------- data-flow cases

    def fan_in(self, h, kids):
        """Several flows into one port (a child's `x`, the container's `y`), listed in random order, from
        producers that sometimes hand on None (spec 5.4: in data-flow-key order, a later value replaces the
        candidate when it is newer or when the candidate is None)."""
        r = self.data_rng
        if r.random() > 0.5:
            return
        for k in kids:
            # outputs a script does not set keep their default: None for some producers
            if y_of(k) is not None and not hasattr(k, "library_name") and r.random() < 0.4:
                k.output_data_ports[y_of(k)].default_value = None
        targets = [(k.state_id, x_of(k), kids[:i]) for i, k in enumerate(kids) if i > 0]
        targets.append((h.state_id, y_of(h), kids))
        for to_state, to_key, before in r.sample(targets, min(len(targets), r.randint(1, 2))):
            sources = [(p.state_id, y_of(p)) for p in before] + [(h.state_id, x_of(h))]
            r.shuffle(sources)
            for src in sources[:r.randint(2, 4)]:
                if src[0] == h.state_id and to_state == h.state_id and r.random() < 0.5:
                    continue
                try:
                    h.add_data_flow(src[0], src[1], to_state, to_key)
                except Exception:  # noqa: BLE001 - the same flow twice is refused; then it stays one
                    pass

    def broken_data_flows(self, h, kids):
        """Data flows RAFCON's rules refuse but its loader keeps (spec 2.10, 5.4): from or to a state that is
        no child or a port that does not exist deliver nothing; into the container's output from a state that
        is no child, the container aborts with a KeyError when it computes its outputs."""
        r = self.data_rng
        if r.random() > 0.35:
            return
        me, stranger, missing = h.state_id, "NOSUCH", 97
        for _ in range(r.randint(1, 3)):
            k = r.choice(kids)
            cases = [
                (stranger, 0, k.state_id, x_of(k)),               # from a state that is no child
                (k.state_id, missing, k.state_id, x_of(k)),        # from a port the child does not have
                (me, missing, k.state_id, x_of(k)),                # from a port the container does not have
                (me, x_of(h), stranger, 0),                        # to a state that is no child
                (me, x_of(h), k.state_id, missing),                # to a port the child does not have
                (k.state_id, y_of(k), me, missing),                # to a port the container does not have
                (k.state_id, x_of(k), me, y_of(h)),                # from a child's input
            ]
            if r.random() < 0.1:
                # the container aborts with KeyError
                cases = [(stranger, 0, me, y_of(h)), (me, missing, me, y_of(h)), (me, y_of(h), me, y_of(h))]
            raw_data_flow(h, *r.choice(cases))


def raw_data_flow(container, from_state, from_key, to_state, to_key):
    """Adds a data flow without RAFCON's checks (as its loader attaches data flows): RAFCON's private dict of
    them, or (through rafcon_rs.compat) rafcon-rs's private hook for the same."""
    from weakref import ref
    from rafcon.core.state_elements.data_flow import DataFlow

    fid = max(list(container.data_flows) + [0]) + 1
    if hasattr(container, "_attach_data_flow"):
        container._attach_data_flow(from_state, from_key, to_state, to_key, fid)
        return
    f = DataFlow(from_state, from_key, to_state, to_key, fid, safe_init=False)
    container._data_flows[fid] = f
    f._parent = ref(container)


# ---------------------------------------------------------------------- what scripts see (spec 4.2-4.4)

# Records what get_previously_executed_state() gives (class, name, final outcome) in `p_<name>`.
PREV = ("    p = self.get_previously_executed_state()",
        "    fo = p.final_outcome",
        "    gvm.set_variable('p_' + self.name, [type(p).__name__, p.name, None if fo is None else [fo.outcome_id, fo.name]])")


def _script_case(g):
    """A container of states that look at what ran before them: the first child finds its container, error
    handlers read the outcome of the state before and route on it, states return unhashable or unknown
    values, states without output ports write `outputs` (a hand-set `error` too). It has the generated
    states' ports x and y, so it can be any child of a generated hierarchy."""
    r = g.rng
    roll = r.random()
    if roll < 0.2:
        return _script_preemptive(g)
    if roll < 0.4:
        return _script_barrier(g)
    return _script_sequence(g)


def _script_state(g, kind, x_default=0):
    """An execution state of one of the kinds the script cases use; all record their predecessor."""
    from rafcon.core.states.execution_state import ExecutionState

    r = g.rng
    sid = g.sid()
    s = ExecutionState("s" + sid, state_id=sid)
    lines = ["def execute(self, inputs, outputs, gvm):"] + list(PREV)
    if kind != "bare" or r.random() < 0.5:
        s.add_input_data_port("x", "int", x_default)
    if kind == "bare":
        # no output ports: what it writes goes nowhere, a hand-set error included (RAFCON 2.5.2)
        lines += ["    outputs['error'] = 'hand'", "    outputs['z'] = 1",
                  "    return %s" % r.choice(["'aborted'", "0", "-1"])]
    else:
        s.add_output_data_port("y", "int", 0)
        lines.append("    x = inputs.get('x') or 0")
        lines.append("    outputs['y'] = x + %d" % r.randint(1, 5))
    if kind == "fallible":
        s.add_outcome("o1")
        lines.append("    return " + r.choice([
            "[x]", "{x: 1}", "{x}", "(x, [1])",  # unhashable: TypeError as `error`, outcome -1
            "(x, 1)", "self.outcomes[0]",  # unknown: outcome -1, no error
            "0", "'o1'", "1 if x % 2 else 0"]))
        lines.insert(len(PREV) + 1, "    if inputs.get('x') == 3:\n        raise ValueError('planned %d' % inputs['x'])")
    elif kind == "handler":
        # the classic error handler: routes on the outcome of the state before it
        s.add_outcome("was_error")
        lines += ["    gvm.set_variable('e_' + self.name, repr(inputs.get('error')))",
                  "    return 'was_error' if fo is not None and fo.outcome_id == -1 else 'success'"]
    elif kind in ("record", "first"):
        if kind == "first":
            # RAFCON misses a preemption of a state that starts after it: the first branch finishes once its
            # siblings wait
            lines.append("    self.wait_for_interruption(0.3)")
        lines.append("    return 0")
    elif kind == "waits":
        lines += ["    self.preemptive_wait()", "    return 0"]
    s.script_text = "\n".join(lines) + "\n"
    return s


def _script_sequence(g):
    from rafcon.core.states.hierarchy_state import HierarchyState

    r = g.rng
    h = g.new(HierarchyState, "h", r.randint(0, 4))
    plan = ["record"]
    for _ in range(r.randint(1, 3)):
        plan += r.choice([["fallible", "handler"], ["bare", "handler"], ["fallible"], ["record"], ["bare"]])
    kids = [_script_state(g, k) for k in plan]
    for k in kids:
        h.add_state(k)
    h.set_start_state(kids[0])
    for k in kids:
        if "x" in [p.name for p in k.input_data_ports.values()]:
            h.add_data_flow(h.state_id, x_of(h), k.state_id, x_of(k))
    h.add_data_flow(kids[0].state_id, y_of(kids[0]), h.state_id, y_of(h))
    for i, k in enumerate(kids):
        nxt = kids[i + 1] if i + 1 < len(kids) else None
        for oid in sorted(k.outcomes):
            if oid == -2 or (oid == -1 and nxt is not None and r.random() < 0.15):
                continue  # unconnected -1: propagates up
            if nxt is not None:
                h.add_transition(k.state_id, oid, nxt.state_id, None)
            else:
                h.add_transition(k.state_id, oid, h.state_id, 0 if oid >= 0 else -1)
    return h


def _script_preemptive(g):
    """Branches find the preemptive state; a preempted state's handler reads -2."""
    from rafcon.core.states.hierarchy_state import HierarchyState
    from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState

    r = g.rng
    p = g.new(PreemptiveConcurrencyState, "p", r.randint(0, 4))
    fast = _script_state(g, "first")
    p.add_state(fast)
    p.add_data_flow(p.state_id, x_of(p), fast.state_id, x_of(fast))
    p.add_data_flow(fast.state_id, y_of(fast), p.state_id, y_of(p))
    p.add_transition(fast.state_id, 0, p.state_id, 0)
    for _ in range(r.randint(1, 2)):
        h = g.new(HierarchyState, "h", 0)
        w = _script_state(g, "waits")
        handler = _script_state(g, "handler")
        h.add_state(w)
        h.add_state(handler)
        h.set_start_state(w)
        h.add_transition(w.state_id, 0, h.state_id, 0)
        h.add_transition(w.state_id, -2, handler.state_id, None)
        h.add_transition(handler.state_id, 0, h.state_id, -2)
        h.add_transition(handler.state_id, 1, h.state_id, -2)
        p.add_state(h)
    return p


def _script_barrier(g):
    """Branches and the decider find the barrier state."""
    from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState, UNIQUE_DECIDER_STATE_ID

    r = g.rng
    b = g.new(BarrierConcurrencyState, "b", r.randint(0, 4))
    decider = b.states[UNIQUE_DECIDER_STATE_ID]
    for i in range(r.randint(1, 2)):
        k = _script_state(g, r.choice(["record", "fallible"]))
        b.add_state(k)
        b.add_data_flow(b.state_id, x_of(b), k.state_id, x_of(k))
        port = decider.add_input_data_port("in%d" % i, "int", 0)
        b.add_data_flow(k.state_id, y_of(k), decider.state_id, port)
    dy = decider.add_output_data_port("sum", "int", 0)
    decider.script_text = "\n".join(["def execute(self, inputs, outputs, gvm):"] + list(PREV) + [
        "    outputs['sum'] = sum(v for v in inputs.values() if isinstance(v, int))",
        "    return 0"]) + "\n"
    b.add_data_flow(decider.state_id, dy, b.state_id, y_of(b))
    b.add_transition(decider.state_id, 0, b.state_id, 0)
    return b


def _root_script(g):
    """A machine that is one execution state: its predecessor is itself, its outputs are its script's whole
    dict (without output ports: nothing of it)."""
    from rafcon.core.states.execution_state import ExecutionState

    r = g.rng
    sid = g.sid()
    s = ExecutionState("r" + sid, state_id=sid)
    for i in range(r.randint(0, 2)):
        s.add_output_data_port("out%d" % i, "int", i)
    end = r.choice(["return 0", "return 'aborted'", "raise ValueError('root failed')", "return [1]",
                    "return (1, 2)"])
    s.script_text = "\n".join(["def execute(self, inputs, outputs, gvm):"] + list(PREV) + [
        "    outputs['out0'] = 7",
        "    outputs['extra'] = [1, 'two']",
        "    if %r:" % (r.random() < 0.3),
        "        outputs['error'] = 'hand'",
        "    " + end]) + "\n"
    return s


Gen.script_case = _script_case
Gen.root_script = _root_script


def x_of(state):
    """The id of a generated state's input `x`."""
    return state.get_io_data_port_id_from_name_and_type("x", _input())


def y_of(state):
    """The id of a generated state's output `y`."""
    return state.get_io_data_port_id_from_name_and_type("y", _output())


def _input():
    from rafcon.core.state_elements.data_port import InputDataPort
    return InputDataPort


def _output():
    from rafcon.core.state_elements.data_port import OutputDataPort
    return OutputDataPort


def generate(seed, folder, libraries=()):
    from rafcon.core.state_machine import StateMachine
    from rafcon.core.storage import storage

    g = Gen(random.Random(seed), libraries)
    g.data_rng = random.Random(-seed)
    root = g.root_script() if g.rng.random() < 0.08 else g.hierarchy(0)
    storage.save_state_machine_to_path(StateMachine(root), folder, delete_old_state_machine=True, as_copy=True)


def generate_libraries(folder, n=3):
    """Library machines under folder/: a hierarchy each, with input x and output y like every generated state."""
    from rafcon.core.state_machine import StateMachine
    from rafcon.core.storage import storage

    names = []
    for i in range(n):
        g = Gen(random.Random(-1 - i))
        g.n = 90000 + 100 * i
        root = g.hierarchy(2)
        name = "lib%d" % i
        storage.save_state_machine_to_path(StateMachine(root), os.path.join(folder, name),
                                           delete_old_state_machine=True, as_copy=True)
        names.append(name)
    return names


def mount(libraries):
    """Makes RAFCON find LIBRARY_ROOT in `libraries` (a folder)."""
    from rafcon.core.config import global_config
    import rafcon.core.singleton as core

    global_config.set_config_value("LIBRARY_PATHS", {LIBRARY_ROOT: libraries})
    core.library_manager.initialize()


# ------------------------------------------------------------------------------------------------ running


def plain(v):
    """Values as both sides report them in JSON (an exception: its type name)."""
    if isinstance(v, BaseException):
        return type(v).__name__
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    return v


def run_rafcon(folder, libraries):
    """In a fresh process (RAFCON's singletons): load, run to the end, report."""
    import builtins
    builtins.__dict__.setdefault("_", lambda s: s)
    import rafcon.core.singleton as core
    from rafcon.core.storage import storage

    mount(libraries)
    sm = storage.load_state_machine_from_path(folder)
    core.state_machine_manager.add_state_machine(sm)
    core.state_machine_execution_engine.start(sm.state_machine_id)
    if not core.state_machine_execution_engine.join(RAFCON_PATIENCE):
        return {"error": "timeout"}
    root = sm.root_state
    gvm = core.global_variable_manager
    return {
        "outcome": root.final_outcome.name if root.final_outcome else None,
        "outputs": plain({k: v for k, v in root.output_data.items()}),
        "gvm": plain({k: gvm.get_variable(k) for k in gvm.get_all_keys()}),
        "executed": count(root),
    }


def count(state):
    """RAFCON counts every forward run in `_execution_counter`; a library state's content is its `state_copy`."""
    n = getattr(state, "_execution_counter", 0) + sum(count(c) for c in getattr(state, "states", {}).values())
    copy = getattr(state, "state_copy", None)
    return n + (count(copy) if copy is not None else 0)


def run_ours(binary, folder, libraries):
    p = subprocess.run([binary, "run", folder, "--json", "--no-history", "--log-level", "error",
                        "--library-path", "%s=%s" % (LIBRARY_ROOT, libraries)],
                       capture_output=True, text=True, timeout=60)
    try:
        r = json.loads(p.stdout)
    except ValueError:
        return {"error": "exit %d: %s" % (p.returncode, p.stderr[-500:])}
    return {
        "outcome": r["outcome"]["name"],
        "outputs": plain(r["outputs"]),
        "gvm": plain(r["global_variables"]),
        "executed": r["states_executed"],
    }


def saved_alike(binary, folder, libraries):
    """`rafcon save` of the machine RAFCON wrote gives the same files, byte for byte (None), or what differs."""
    import filecmp
    import shutil

    copy = folder + ".saved"
    shutil.rmtree(copy, ignore_errors=True)
    p = subprocess.run([binary, "save", folder, copy, "--library-path", "%s=%s" % (LIBRARY_ROOT, libraries)],
                       capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        return "rafcon save failed: " + p.stderr[-300:]

    def differ(a, b):
        c = filecmp.dircmp(a, b, ignore=["__pycache__"])
        out = [os.path.join(a, n) for n in c.left_only + c.right_only + c.diff_files + c.funny_files]
        for sub in c.common_dirs:
            out += differ(os.path.join(a, sub), os.path.join(b, sub))
        return out

    filecmp.clear_cache()
    bad = differ(folder, copy)
    shutil.rmtree(copy, ignore_errors=True)
    return ", ".join(bad) if bad else None


def normalise(r):
    # `rafcon run --json` renders objects it cannot show as JSON as their repr: compare exceptions by type name
    out = dict(r)
    for key in ("outputs", "gvm"):
        if key in out:
            out[key] = {k: (v.split("(")[0] if isinstance(v, str) and v.endswith(")") and "Error(" in v else v)
                        for k, v in out[key].items()}
    return out


def compat_child(args, python=None, seed=None, folder=None, libraries=None, names=(), theirs=None):
    """--compat-python: the same generator and RAFCON run through `import rafcon_rs.compat`.

    Called with args it is the child process: `--compat-child generate|rafcon-generate SEED FOLDER LIBRARIES
    NAMES...` or `--compat-child run FOLDER LIBRARIES`; it imports rafcon_rs.compat first (not for
    rafcon-generate) and generates or runs. Called in the parent it checks one machine and returns what differs
    from RAFCON (None if nothing): the generator run in a fresh process by RAFCON and by rafcon_rs.compat must
    save the same folder byte for byte (transition and data flow ids count per process, so both start fresh;
    statemachine.json's creation time is masked), and the machine RAFCON saved must run alike (without
    `executed`: it counts RAFCON's private `_execution_counter`)."""
    import filecmp
    import re
    import shutil
    if args is not None:
        if not args[0].startswith("rafcon-"):
            import rafcon_rs.compat  # noqa: F401  (before any rafcon import: RAFCON's names resolve to rafcon-rs)
        if args[0].endswith("generate"):
            mount(args[3])
            generate(int(args[1]), args[2], args[4:])
        else:
            print(json.dumps(run_rafcon(args[1], args[2])), flush=True)
        sys.stdout.flush()
        os._exit(0)
    me = os.path.abspath(__file__)
    copies = {}
    for mode, py in (("rafcon-generate", sys.executable), ("generate", python)):
        copies[mode] = copy = "%s.%s" % (folder, mode)
        shutil.rmtree(copy, ignore_errors=True)
        p = subprocess.run([py, me, "--compat-child", mode, str(seed), copy, libraries] + list(names),
                           capture_output=True, text=True, timeout=120)
        if p.returncode != 0:
            return "%s failed: %s" % (mode, p.stderr[-500:])
    masked = re.compile(r'"(creation_time|last_update)": "[^"]*"')
    bad = []

    def differ(a, b):
        c = filecmp.dircmp(a, b, ignore=["__pycache__"])
        bad.extend(os.path.join(a, n) for n in c.left_only + c.right_only + c.funny_files)
        for n in c.common_files:
            x, y = open(os.path.join(a, n), "rb").read(), open(os.path.join(b, n), "rb").read()
            if n == "statemachine.json":
                x, y = masked.sub("", x.decode()), masked.sub("", y.decode())
            if x != y:
                bad.append(os.path.join(a, n))
        for sub in c.common_dirs:
            differ(os.path.join(a, sub), os.path.join(b, sub))

    differ(copies["rafcon-generate"], copies["generate"])
    for copy in copies.values():
        shutil.rmtree(copy, ignore_errors=True)
    if bad:
        return "generated differently: " + ", ".join(os.path.relpath(b, copies["rafcon-generate"]) for b in bad)
    p = subprocess.run([python, me, "--compat-child", "run", folder, libraries], capture_output=True, text=True,
                       timeout=RAFCON_PATIENCE + 60)
    try:
        run = json.loads(p.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return "run failed: " + p.stderr[-500:]
    want = {k: v for k, v in theirs.items() if k != "executed"}
    got = {k: v for k, v in run.items() if k != "executed"}
    return None if want == got else "ran differently: %s" % json.dumps(got)

def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--rafcon-run":
        print(json.dumps(run_rafcon(sys.argv[2], sys.argv[3])), flush=True)
        os._exit(0)  # a hung RAFCON leaves threads behind that would keep the process alive
    if len(sys.argv) >= 2 and sys.argv[1] == "--compat-child":
        compat_child(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rafcon", default=os.path.join(HERE, "..", "target", "release", "rafcon"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--show", action="store_true", help="print both results of every machine")
    ap.add_argument("--compat-python", metavar="PY",
                    help="also run the generator and each machine with PY and `import rafcon_rs.compat` first (issue "
                         "#13): the saved folders must be RAFCON's byte for byte and the runs alike")
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="rafcon-differential-")
    libraries = os.path.join(out, "libraries")
    names = generate_libraries(libraries)
    mount(libraries)
    differ = hung = 0
    for i in range(a.count):
        seed = a.seed + i
        folder = os.path.join(out, "m%05d" % seed)
        generate(seed, folder, names)
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "--rafcon-run", folder, libraries],
                           capture_output=True, text=True, timeout=RAFCON_PATIENCE + 60)
        try:
            theirs = json.loads(p.stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            theirs = {"error": p.stderr[-500:]}
        if theirs.get("error") == "timeout":
            hung += 1
            print("RAFCON HUNG on %s (skipped)" % folder)
            continue
        ours = run_ours(a.rafcon, folder, libraries)
        files = saved_alike(a.rafcon, folder, libraries)
        if files:
            ours["saved differently"] = files
        if a.compat_python:
            problem = compat_child(None, a.compat_python, seed, folder, libraries, names, theirs)
            if problem:
                ours["rafcon_rs.compat"] = problem
        if a.show:
            print("%s\n  RAFCON: %s\n  ours:   %s" % (folder, json.dumps(theirs), json.dumps(ours)))
        if normalise(theirs) != normalise(ours):
            differ += 1
            print("DIFFER %s\n  RAFCON: %s\n  ours:   %s" % (folder, json.dumps(theirs), json.dumps(ours)))
        elif a.out is None:
            import shutil
            shutil.rmtree(folder, ignore_errors=True)
    if a.out is None and not differ:
        import shutil
        shutil.rmtree(out, ignore_errors=True)
        out = "nothing kept"
    print("%d machines, %d differ, %d skipped because RAFCON hung (%s)" % (a.count, differ, hung, out))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
