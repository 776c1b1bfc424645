"""rafcon-rs's own Python API (docs/python.md): load, validate, save, build and edit (with undo), run and
debug RAFCON state machines. The objects are RAFCON's own classes (`rafcon.core.states.*`,
`rafcon.core.state_machine.StateMachine`): what this module returns is what `rafcon_rs.compat` programs and
scripts see."""

import os

from rafcon_rs import _native


class Diagnostic(object):
    """One problem `validate` (or loading) found: `severity` ("error" or "warning"), `rule` (e.g.
    `transition-target-invalid`), `message`, `file`, `state_path` (ids joined by `/`), `state_names`."""

    __slots__ = ("severity", "rule", "message", "file", "state_path", "state_names")

    def __init__(self, d):
        for k in self.__slots__:
            setattr(self, k, d.get(k))

    @property
    def is_error(self):
        return self.severity == "error"

    def __repr__(self):
        return "Diagnostic(%s, %s, %r, state_path=%r)" % (self.severity, self.rule, self.message, self.state_path)

    def __str__(self):
        where = " [%s]" % self.state_names if self.state_names else ""
        return "%s %s%s: %s" % (self.severity, self.rule, where, self.message)


class LoadError(ValueError):
    """A folder that holds no loadable state machine; `diagnostics` says why."""

    def __init__(self, message, diagnostics):
        ValueError.__init__(self, message)
        self.diagnostics = diagnostics


class RunResult(object):
    """How a run ended: `outcome` (an `Outcome`), `outputs` (the root's, by name), `global_variables` (all of
    them, by name), `states_executed`, `exec_s`, `history` (one dict per record with RAFCON's keys, values as
    they are), `history_items` (RAFCON's history item objects)."""

    def __init__(self, result, machine, history):
        from rafcon.core.state_elements.logical_port import Outcome
        outcome_id, outcome_name = result["outcome"]
        self.outcome = Outcome._of(machine.root_state, outcome_id, outcome_name)
        self.outputs = result["outputs"]
        self.states_executed = result["states_executed"]
        self.exec_s = result["exec_s"]
        gvm = _native.gvm()
        self.global_variables = {k: gvm.get_variable(k) for k in gvm.get_all_keys()}
        self._history = history
        self._items = None
        self._records = None

    @property
    def history_items(self):
        """RAFCON's history items of the run (made from the run's records when first asked for)."""
        if self._items is None:
            self._items = list(self._history)
        return self._items

    @property
    def history(self):
        """The run's execution history: one dict per item, RAFCON's keys."""
        if self._records is None:
            self._records = [_record(item) for item in _flatten(self.history_items)]
        return self._records

    @property
    def states(self):
        """The path of every state that ran (call records), in the order they started."""
        return [r["path"] for r in self.history if r["item_type"] == "CallItem"]

    @property
    def state_names(self):
        """The name of every state that ran, in the order they started."""
        return [r["state_name"] for r in self.history if r["item_type"] == "CallItem"]

    def __repr__(self):
        return "RunResult(outcome=%r, outputs=%r, states_executed=%d)" % (self.outcome.name, self.outputs,
                                                                           self.states_executed)


def _flatten(items):
    for item in items:
        yield item
        for h in getattr(item, "execution_histories", ()):
            for sub in _flatten(list(h)):
                yield sub


def _record(item):
    """A history item as a dict with RAFCON's keys, the data as the values themselves."""
    d = item.to_dict(pickled=False)
    if hasattr(item, "child_state_input_output_data"):
        d["input_output_data"] = dict(item.child_state_input_output_data)
        d["scoped_data"] = {getattr(v, "name", k): getattr(v, "value", v) for k, v in item.scoped_data.items()}
    return d


class Execution(object):
    """A run in the background, controlled like `rafcon debug` controls it: `pause`, `resume`, `step_into`,
    `step_over`, `step_out`, `step_back`, `run_to(state)`, breakpoints, `stop`, `wait`; `events()` iterates
    over what happens (dicts with a `type`: entered, left, held, mode, log, run_finished, ...)."""

    def __init__(self, machine, native, history):
        self.machine = machine
        self._native = native
        self._history = history

    def _path(self, state):
        return self.machine._path_of(state)

    def pause(self):
        self._native.pause()

    def resume(self):
        self._native.resume()

    def step_into(self):
        self._native.step_into()

    def step_over(self):
        self._native.step_over()

    def step_out(self):
        self._native.step_out()

    def step_back(self):
        self._native.step_back()

    def run_to(self, state):
        """Runs until right before `state` (a state object, or a path of ids or names)."""
        self._native.run_to(self._path(state))

    def add_breakpoint(self, state):
        return self._native.add_breakpoint(self._path(state))

    def remove_breakpoint(self, state):
        self._native.remove_breakpoint(self._path(state))

    @property
    def breakpoints(self):
        return self._native.breakpoints()

    def stop(self):
        self._native.stop()

    @property
    def mode(self):
        """The engine's mode: STARTED, PAUSED, STEP_MODE, RUN_TO_SELECTED_STATE, STOPPED, FINISHED, ..."""
        return self._native.mode

    @property
    def finished(self):
        return self._native.finished

    @property
    def holds(self):
        """(path, at a breakpoint) of each place where execution holds now."""
        return self._native.holds()

    def wait_for_hold(self, timeout=None):
        """Waits until execution holds (a step done, a breakpoint, a pause) or the run ends: whether it holds."""
        return self._native.wait_for_hold(timeout)

    def wait(self, timeout=None):
        """Waits for the run's end (Ctrl-C stops it) and returns its `RunResult`; `None` on timeout."""
        r = self._native.join(timeout)
        if r is None:
            return None
        self._history._run_ended()
        return RunResult(r, self.machine, self._history)

    def events(self, timeout=None):
        """The run's events, as they happen, until its end (the run must be started with `events=True`)."""
        while True:
            e = self._native.next_event(timeout)
            if e is None:
                return
            yield e

    @property
    def active_states(self):
        """(path, name, class name, status) of every running state."""
        return self._native.active_states()

    @property
    def history(self):
        """RAFCON's in-memory execution history of this run (its root branch)."""
        return list(self._history)


def install_machine_methods(StateMachine):
    """The native API on RAFCON's `StateMachine` class (called by rafcon/core/state_machine.py): one class for
    both APIs."""

    def _path_of(self, state):
        from rafcon.core.states.state import State
        if isinstance(state, State):
            return state.get_path()
        return _native.resolve_path(self._doc(), str(state))

    def validate(self):
        """Every problem `rafcon validate` reports for the machine as it is now: `Diagnostic`s."""
        return [Diagnostic(d) for d in _native.validate(self._doc())]

    def save(self, path):
        """Writes the machine to folder `path` as RAFCON writes it (byte for byte what `rafcon save`
        writes)."""
        from rafcon.core.storage import storage
        storage.save_state_machine_to_path(self, path)

    def start(self, inputs=None, global_variables=None, mode="run", state=None, start_from=None, breakpoints=(),
              events=False, preemption_grace=2.0):
        """Starts a run in the background and returns its `Execution`. `mode`: "run", "step" (hold before the
        first state), "run_to" (hold before `state`), "run_selected" (run `state`, then hold), "run_only" (run
        only `state`); `start_from`: a state to start at; `breakpoints`: states to hold before; `events`: keep
        every event for `Execution.events()`."""
        from rafcon.core.config import global_config
        gvm = _native.gvm()
        for k, v in (global_variables or {}).items():
            gvm.set_variable(k, v)
        doc = self._doc()
        history = self._add_new_execution_history()
        native = _native.start(
            doc, list((inputs or {}).items()), mode, None if state is None else self._path_of(state),
            None if start_from is None else self._path_of(start_from), events,
            bool(global_config.get_config_value("IN_MEMORY_EXECUTION_HISTORY_ENABLE", True)),
            bool(global_config.get_config_value("SCRIPT_RECOMPILATION_ON_STATE_EXECUTION", True)),
            preemption_grace, [self._path_of(b) for b in breakpoints])
        history._attach(native, self)
        return Execution(self, native, history)

    def run(self, inputs=None, global_variables=None, start_from=None, timeout=None):
        """Runs the machine to its end and returns its `RunResult` (`None` if `timeout` passed first: the run
        is stopped then)."""
        ex = start(self, inputs, global_variables, start_from=start_from)
        result = ex.wait(timeout)
        if result is None:
            ex.stop()
            ex.wait(10)
        return result

    def undo(self):
        """Takes back the newest edit made since editing history was switched on (`keep_history()`); whether
        there was one."""
        return _native.undo(self._doc(), False)

    def redo(self):
        return _native.undo(self._doc(), True)

    def keep_history(self, keep=True):
        """Keeps every edit from now on for `undo`/`redo` (off for machines built through RAFCON's API)."""
        _native.keep_history(self._doc(), keep)

    def tree(self):
        """The hierarchy as text, one line per state (name, id, type, outcomes), children indented."""
        lines = []

        def walk(state, depth):
            outcomes = ", ".join("%d %s" % (i, o.name) for i, o in sorted(state.outcomes.items()) if i >= 0)
            lines.append("%s%s [%s] %s (%s)" % ("  " * depth, state.name, state.state_id, type(state).__name__,
                                                outcomes))
            for child in getattr(state, "states", {}).values():
                walk(child, depth + 1)
        walk(self.root_state, 0)
        return "\n".join(lines)

    def states(self):
        """Every state object of the machine (library contents excluded), depth first."""
        out = []

        def walk(state):
            out.append(state)
            for child in getattr(state, "states", {}).values():
                walk(child)
        walk(self.root_state)
        return out

    for f in (_path_of, validate, save, start, run, undo, redo, keep_history, tree, states):
        setattr(StateMachine, f.__name__, f)


def load(path, libraries=None, config=None, keep_history=True):
    """Loads the state machine folder `path` and returns it (a `StateMachine`; its problems: `validate()`).
    `libraries`: library root key → folder (as `LIBRARY_PATHS`); `config`: a RAFCON config.yaml whose
    `LIBRARY_PATHS` to use; neither: the roots `rafcon run` uses (`~/.config/rafcon/config.yaml`,
    `RAFCON_LIBRARY_PATH`, rafcon-rs's generic libraries). `LoadError` if it holds no machine."""
    from rafcon.core.state_machine import StateMachine
    roots = None if libraries is None else [(str(k), os.fspath(v)) for k, v in libraries.items()]
    doc, diagnostics = _native.load(os.fspath(path), roots, None if config is None else os.fspath(config))
    found = [Diagnostic(d) for d in diagnostics]
    if doc is None:
        raise LoadError("%s holds no state machine: %s" % (
            path, "; ".join(d.message for d in found if d.is_error) or "no root state"), found)
    sm = StateMachine._of_doc(doc)
    sm.file_system_path = os.fspath(path)
    if keep_history:
        sm.keep_history(True)
    return sm


def new(root_state, keep_history=True):
    """A new state machine around `root_state` (a state made with the state classes), with undo."""
    from rafcon.core.state_machine import StateMachine
    sm = StateMachine(root_state)
    if keep_history:
        sm.keep_history(True)
    return sm


def set_library_paths(libraries):
    """Mounts these library roots (root key → folder) for the library states programs make
    (`LibraryState("generic", "wait")`), replacing the ones mounted before."""
    return [m for _, m in _native.set_library_roots([(str(k), os.fspath(v)) for k, v in libraries.items()])]


def global_variables():
    """The process's global variable manager (`gvm` of every script)."""
    return _native.gvm()
