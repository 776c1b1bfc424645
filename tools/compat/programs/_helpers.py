"""What the acceptance programs print, in one normalised form. Uses RAFCON's public API only, so it reads the
model the same way under RAFCON 2.5.2 and under `import rafcon_rs.compat`.

Everything printed is deterministic: dicts sorted by key, ids the programs chose, no paths of this machine, no
timestamps or run ids. Random ids (a state `group_states` creates, a machine's root made without an id) are
shown as `<id1>`, `<id2>`, … in order of appearance, through `Ids`.
"""

import hashlib
import os
import re
import sys
import time

# statemachine.json records when the machine was made or saved: the one thing in a saved folder that differs
# from run to run (and from RAFCON to rafcon-rs); digests show it as <time>
TIME_FIELD = re.compile(rb'("(?:creation_time|last_update)": )"[^"]*"')


def show(*parts):
    print(*parts)
    sys.stdout.flush()


def fmt(v):
    """A value as a deterministic string: dicts and sets sorted, exceptions by class name, types by name."""
    if isinstance(v, BaseException):
        return "<%s>" % type(v).__name__
    if isinstance(v, type):
        return "<type %s>" % v.__name__
    if isinstance(v, dict):
        return "{" + ", ".join("%s: %s" % (fmt(k), fmt(x)) for k, x in sorted(v.items(), key=lambda kv: repr(kv[0]))) + "}"
    if isinstance(v, (set, frozenset)):
        return "{" + ", ".join(sorted(fmt(x) for x in v)) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, tuple):
        return "(" + ", ".join(fmt(x) for x in v) + ("," if len(v) == 1 else "") + ")"
    if isinstance(v, float):
        return repr(round(v, 9))
    if v is None or isinstance(v, (bool, int, str, bytes)):
        return repr(v)
    return "<%s>" % type(v).__name__  # other objects: their class (a repr would show an address)


class Ids:
    """Shows fixed ids as they are and other ids as `<idN>` (random ids RAFCON generates)."""

    def __init__(self, fixed=()):
        self.fixed = set(fixed)
        self.seen = {}

    def __call__(self, sid):
        if sid is None or sid in self.fixed:
            return sid
        if sid not in self.seen:
            self.seen[sid] = "<id%d>" % (len(self.seen) + 1)
        return self.seen[sid]


def _ports(ports):
    return ", ".join("%d:%s:%s=%s" % (p.data_port_id, p.name, p.data_type.__name__, fmt(p.default_value))
                     for _, p in sorted(ports.items()))


def tree(state, ids=None, indent=0, out=None):
    """The state and everything in it: class, id, name, outcomes, ports, scoped variables, start state,
    transitions, data flows, children (sorted by id)."""
    ids = ids or (lambda s: s)
    pad = "  " * indent
    lines = [] if out is None else out
    lines.append("%s%s %s %r" % (pad, type(state).__name__, ids(state.state_id), state.name))
    lines.append("%s  outcomes: %s" % (pad, ", ".join("%d:%s" % (k, o.name) for k, o in sorted(state.outcomes.items()))))
    if state.input_data_ports:
        lines.append("%s  inputs: %s" % (pad, _ports(state.input_data_ports)))
    if state.output_data_ports:
        lines.append("%s  outputs: %s" % (pad, _ports(state.output_data_ports)))
    if type(state).__name__ == "LibraryState":
        lines.append("%s  library: %s/%s" % (pad, state.library_path, state.library_name))
        lines.append("%s  runtime inputs: %s use %s" % (pad, fmt(dict(state.input_data_port_runtime_values)),
                                                        fmt(dict(state.use_runtime_value_input_data_ports))))
        lines.append("%s  runtime outputs: %s use %s" % (pad, fmt(dict(state.output_data_port_runtime_values)),
                                                         fmt(dict(state.use_runtime_value_output_data_ports))))
        copy = state.state_copy
        lines.append("%s  copy: %s %s %r" % (pad, type(copy).__name__, ids(copy.state_id), copy.name))
    if hasattr(state, "states") and type(state).__name__ != "LibraryState":
        if state.scoped_variables:
            lines.append("%s  scoped: %s" % (pad, _ports(state.scoped_variables)))
        lines.append("%s  start: %s" % (pad, ids(state.start_state_id)))
        for tid, t in sorted(state.transitions.items()):
            lines.append("%s  transition %d: %s.%s -> %s.%s" % (pad, tid, ids(t.from_state), t.from_outcome,
                                                                 ids(t.to_state), t.to_outcome))
        for did, d in sorted(state.data_flows.items()):
            lines.append("%s  data flow %d: %s.%s -> %s.%s" % (pad, did, ids(d.from_state), d.from_key,
                                                                ids(d.to_state), d.to_key))
        for sid in sorted(state.states, key=lambda s: ids(s)):
            tree(state.states[sid], ids, indent + 1, lines)
    if out is None:
        for line in lines:
            show(line)
    return lines


def digest(folder):
    """Every file under a saved machine's folder: relative path and a hash of its bytes (COMPAT_SHOW_FILES=1 also
    prints each file, to see what differs)."""
    for base, dirs, files in sorted(os.walk(folder)):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            path = os.path.join(base, name)
            with open(path, "rb") as f:
                data = f.read()
            if name == "statemachine.json":
                data = TIME_FIELD.sub(rb'\1"<time>"', data)
            rel = os.path.relpath(path, folder)
            show("file %s %s" % (rel, hashlib.sha256(data).hexdigest()[:16]))
            if os.environ.get("COMPAT_SHOW_FILES"):
                show(data.decode("utf-8", "replace"))


def files(folder):
    """Relative paths of all files under a folder, sorted."""
    out = []
    for base, dirs, names in os.walk(folder):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        out += [os.path.relpath(os.path.join(base, n), folder) for n in names]
    return sorted(out)


def _item(item, ids):
    kind = type(item).__name__
    text = "%s %s %r" % (kind, "/".join(ids(p) for p in item.path.split("/")), item.state_reference.name)
    if hasattr(item, "call_type_str"):
        text += " " + item.call_type_str
    if kind == "ReturnItem":
        o = item.outcome
        text += " -> %s" % (None if o is None else "%d:%s" % (o.outcome_id, o.name))
    return text


def history_lines(history, ids=None, indent=0):
    """One line per history item: its class, the state's path, name, call type and (returns) outcome;
    a ConcurrencyItem's branches follow it, indented, one block per branch."""
    ids = ids or (lambda s: s)
    lines = []
    for item in history:
        lines.append("  " * indent + _item(item, ids))
        if type(item).__name__ == "ConcurrencyItem":
            for i, branch in enumerate(item.execution_histories):
                lines.append("  " * indent + "  branch %d:" % i)
                lines += history_lines(branch, ids, indent + 2)
    return lines


def history(sm, ids=None):
    """The in-memory execution histories of a state machine (one per run)."""
    show("histories: %d" % len(sm.execution_histories))
    for n, h in enumerate(sm.execution_histories):
        show("run %d: %d items" % (n, len(h)))
        for line in history_lines(h, ids, 1):
            show(line)


def executed(sm, run=-1):
    """The names of the states with an EXECUTE call item, in order, from the history of one run (branches of
    concurrency states in branch order)."""
    names = []

    def walk(h):
        for item in h:
            kind = type(item).__name__
            if kind == "CallItem" and item.call_type_str == "EXECUTE":
                names.append(item.state_reference.name)
            elif kind == "ConcurrencyItem":
                for branch in item.execution_histories:
                    walk(branch)

    walk(sm.execution_histories[run])
    return names


def wait_for(condition, what, timeout=10.0):
    """Polls until condition() is true; a failure is printed (and later output differs anyway)."""
    end = time.time() + timeout
    while not condition():
        if time.time() > end:
            show("TIMEOUT waiting for %s" % what)
            return False
        time.sleep(0.005)
    return True


def _matches(item, kind, path, call_type):
    return (type(item).__name__ == kind and item.path == path
            and (call_type is None or getattr(item, "call_type_str", None) == call_type))


def count_items(history, kind, path, call_type=None):
    """How many items of a class (by name) for a state path the history holds, branches of concurrency items
    included."""
    n = 0
    for item in history:
        n += _matches(item, kind, path, call_type)
        for branch in getattr(item, "execution_histories", ()):
            n += count_items(branch, kind, path, call_type)
    return n


class Stepper:
    """Drives the engine step by step and prints what each step added to the history. Each step names the item
    that ends it (RAFCON then waits for the next command), e.g. `step("step_over", "ReturnItem", "ROOT/A")`."""

    def __init__(self, sm, ids=None):
        import rafcon.core.singleton as core
        self.engine = core.state_machine_execution_engine
        self.sm = sm
        self.ids = ids
        self.shown = 0

    def history(self):
        return self.sm.execution_histories[-1] if self.sm.execution_histories else []

    def step(self, command, kind, path, call_type=None, *args):
        before = count_items(self.history(), kind, path, call_type)
        getattr(self.engine, command)(*args)
        wait_for(lambda: count_items(self.history(), kind, path, call_type) > before,
                 "%s after %s" % (kind, command))
        time.sleep(0.05)
        self.report(command)

    def report(self, label):
        lines = history_lines(self.history(), self.ids)
        show("%s: mode %s" % (label, self.engine.status.execution_mode.name))
        for line in lines[self.shown:]:
            show("  + " + line)
        self.shown = len(lines)


def try_call(label, fn, *args, **kwargs):
    """Calls fn; prints the label with the result or the class name of the exception raised."""
    try:
        r = fn(*args, **kwargs)
    except Exception as e:
        show("%s: raises %s" % (label, type(e).__name__))
        return None
    show("%s: ok %s" % (label, fmt(r)))
    return r


def outcome(state):
    o = state.final_outcome
    return None if o is None else "%d:%s" % (o.outcome_id, o.name)


def result(sm):
    """A finished run: the root's final outcome and its output data."""
    root = sm.root_state
    show("final outcome:", outcome(root))
    show("output data:", fmt(dict(root.output_data)))


def setup(library_paths=None):
    """RAFCON's core set-up as its tests do it: default configuration, library paths, libraries loaded."""
    from rafcon.core.config import global_config
    import rafcon.core.singleton as core
    from rafcon.core.start import setup_environment
    setup_environment()
    global_config.set_config_value("LIBRARY_PATHS", dict(library_paths or {}))
    core.library_manager.initialize()


def run(sm, start_state_path=None):
    """Registers a machine, runs it to its end, as RAFCON's tests do."""
    import rafcon.core.singleton as core
    if sm.state_machine_id not in core.state_machine_manager.state_machines:
        core.state_machine_manager.add_state_machine(sm)
    engine = core.state_machine_execution_engine
    engine.start(sm.state_machine_id, start_state_path=start_state_path)
    if not engine.join(30):
        show("TIMEOUT: run did not finish")
    engine.stop()
    return sm
