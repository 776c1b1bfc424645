#!/usr/bin/env python3
"""Differential debugger test against the real RAFCON: the same machine and the same debugger commands (step
into / over / out, backward steps, run to, run (only) the selected state, start from a state, breakpoints,
pause, resume, stop) driven through RAFCON's execution engine and through `rafcon debug --json`, must give the
same execution after every command: where execution holds, the engine mode, the live execution history of
every branch (states entered, left and taken back), and in the end the root's outcome and outputs and the
global variables (run counters and what `backward_execute` saw).

Needs RAFCON's core (`../shared/bench/install_rafcon.sh`); run it with that environment's Python:

    ../.venv-rafcon/bin/python tools/differential_debug.py --count 40 [--seed 1] [--rafcon target/debug/rafcon]

Each case is a machine and a command sequence. The fixed cases are hand-made machines with sequences for the
concurrency rules (step over / out in every holding branch, stepping back into a finished concurrency state,
a stop at a breakpoint); the random cases are generated machines (hierarchies 2-4 deep, barrier and
preemptive concurrency states with 2-3 branches, library states) with command sequences chosen at random
(seeded) while RAFCON runs them, then replayed on `rafcon debug`.

After each command both sides wait until execution has come to rest: every branch holds, waits without a time
limit (a branch waiting to be preempted), or has ended; or the run has ended. RAFCON is observed through its
threads (a state's thread is at rest when it waits on a condition without a timeout or joins a child), `rafcon
debug` through its `wait`. Branches run in parallel, so histories are compared per branch, never as one
interleaving.

Commands are chosen so that the outcome does not depend on thread timing, and so that they avoid RAFCON's
bugs that docs/compatibility.md lists (where rafcon-rs does something else on purpose): run-to targets and
breakpoints lie outside concurrency states, a forward command never follows a backward step, `next`, `finish`
and `back` never follow a breakpoint hold.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import differential as d  # noqa: E402  (sets RAFCON's quiet logging)

# Seconds one case may take on either side before it counts as hung.
PATIENCE = 30
# Seconds `wait` may take after one command.
SETTLE = 15

# ------------------------------------------------------------------------------------------------ generation

BACKWARD = """
def backward_execute(self, inputs, outputs, gvm):
    key = 'b_' + self.name
    gvm.set_variable(key, (gvm.get_variable(key) if gvm.variable_exists(key) else []) + [[inputs['x'], outputs['y']]])
"""


class DebugGen(d.Gen):
    """The machines of tools/differential.py, with deterministic execution states that count their runs and
    record their backward runs in global variables (`c_<name>`, `b_<name>`), and never fail."""

    def hierarchy(self, depth):
        """Gen's hierarchies, with every child's `aborted` outcome connected: RAFCON loses a step-over target
        whose container ends on an unconnected outcome (docs/compatibility.md)."""
        h = super().hierarchy(depth)
        for k in list(h.states.values()):
            if not any(t.from_state == k.state_id and t.from_outcome == -1 for t in h.transitions.values()):
                h.add_transition(k.state_id, -1, h.state_id, -1)
        return h

    def execution(self, kind="plain"):
        from rafcon.core.states.execution_state import ExecutionState

        r = self.rng
        sid = self.sid()
        s = ExecutionState("e" + sid, state_id=sid)
        s.add_input_data_port("x", "int", r.randint(-3, 9))
        s.add_output_data_port("y", "int", r.randint(0, 5))
        self.names.append(s.name)
        extra = 1 if kind == "plain" and r.random() < 0.3 else 0
        if extra:
            s.add_outcome("o1")
        k, c = r.randint(-2, 3), r.randint(-5, 5)
        lines = [
            "def execute(self, inputs, outputs, gvm):",
            "    key = 'c_' + self.name",
            "    gvm.set_variable(key, (gvm.get_variable(key) if gvm.variable_exists(key) else 0) + 1)",
            "    x = inputs['x'] if isinstance(inputs['x'], int) else 0",
        ]
        if kind == "waits":
            lines += ["    self.preemptive_wait()", "    return 0"]
        else:
            if kind == "first":
                # RAFCON misses the preemption of a sibling that starts after the finisher finished (a wait
                # that a pause does not end)
                lines.append("    self.preemptive_wait(0.3)")
            lines.append("    outputs['y'] = x * %d + %d" % (k, c))
            lines.append("    return 'o1' if x % 2 else 'success'" if extra else "    return 0")
        s.script_text = "\n".join(lines) + "\n" + BACKWARD
        return s


def generate(seed, folder, libraries):
    from rafcon.core.state_machine import StateMachine
    from rafcon.core.storage import storage

    g = DebugGen(random.Random(seed), libraries)
    root = g.hierarchy(0)
    storage.save_state_machine_to_path(StateMachine(root), folder, delete_old_state_machine=True, as_copy=True)


def generate_libraries(folder):
    """Two library machines under folder/ (hierarchies with input x and output y), mounted as difflib."""
    from rafcon.core.state_machine import StateMachine
    from rafcon.core.storage import storage

    names = []
    for i in range(2):
        g = DebugGen(random.Random(-7 - i))
        g.n = 80000 + 100 * i
        root = g.hierarchy(2)
        name = "dbg%d" % i
        storage.save_state_machine_to_path(StateMachine(root), os.path.join(folder, name),
                                           delete_old_state_machine=True, as_copy=True)
        names.append(name)
    return names


def fixed_machine(name, folder):
    """The hand-made machines of the fixed cases. `conc`: root R runs A, then the concurrency state C with the
    branches H1 (X1, Y1), H2 (X2, Y2, Z2) and E3, then B. `prconc`: C is preemptive; H1 finishes first, H2
    and E3 wait to be preempted, H2 with a preemption handler P2. `lib`: R runs A, the library state L
    (library `fix`, made by `library`: LX, the hierarchy LH with LY and LZ, LW), B."""
    from rafcon.core.states.hierarchy_state import HierarchyState
    from rafcon.core.states.execution_state import ExecutionState
    from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState
    from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
    from rafcon.core.states.library_state import LibraryState
    from rafcon.core.constants import UNIQUE_DECIDER_STATE_ID
    from rafcon.core.state_machine import StateMachine
    from rafcon.core.storage import storage

    def ex(sid, body="    return 0"):
        s = ExecutionState(sid, state_id=sid)
        s.add_input_data_port("x", "int", 1)
        s.add_output_data_port("y", "int", 0)
        s.script_text = ("def execute(self, inputs, outputs, gvm):\n"
                         "    key = 'c_' + self.name\n"
                         "    gvm.set_variable(key, (gvm.get_variable(key) if gvm.variable_exists(key) else 0) + 1)\n"
                         "    outputs['y'] = inputs['x'] + 1\n" + body + "\n" + BACKWARD)
        return s

    def hier(sid, kids, preempted=None):
        h = HierarchyState(sid, state_id=sid)
        for k in kids:
            h.add_state(k)
        h.set_start_state(kids[0])
        for a, b in zip(kids, kids[1:]):
            h.add_transition(a.state_id, 0, b.state_id, None)
        h.add_transition(kids[-1].state_id, 0, h.state_id, 0)
        if preempted:
            h.add_state(preempted)
            h.add_transition(kids[0].state_id, -2, preempted.state_id, None)
            h.add_transition(preempted.state_id, 0, h.state_id, -2)
        return h

    if name == "library":
        # the library `fix`: LX, then the hierarchy LH (LY, LZ), then LW
        root = hier("LC", [ex("LX"), hier("LH", [ex("LY"), ex("LZ")]), ex("LW")])
    elif name == "lib":
        lib = LibraryState(d.LIBRARY_ROOT, "fix", name="L", state_id="L")
        root = hier("R", [ex("A"), lib, ex("B")])
    else:
        if name == "conc":
            c = BarrierConcurrencyState("C", state_id="C")
            branches = [hier("H1", [ex("X1"), ex("Y1")]), hier("H2", [ex("X2"), ex("Y2"), ex("Z2")]), ex("E3")]
        else:
            c = PreemptiveConcurrencyState("C", state_id="C")
            wait = "    self.preemptive_wait()\n    return 0"
            branches = [hier("H1", [ex("X1", "    self.preemptive_wait(0.3)\n    return 0"), ex("Y1")]),
                        hier("H2", [ex("X2", wait), ex("Y2")], preempted=ex("P2")), ex("E3", wait)]
        for b in branches:
            c.add_state(b)
        if name == "conc":
            decider = c.states[UNIQUE_DECIDER_STATE_ID]
            decider.script_text = "def execute(self, inputs, outputs, gvm):\n    return 0\n"
            c.add_transition(UNIQUE_DECIDER_STATE_ID, 0, c.state_id, 0)
        else:
            c.add_transition("H1", 0, c.state_id, 0)
        root = hier("R", [ex("A"), c, ex("B")])
    storage.save_state_machine_to_path(StateMachine(root), folder, delete_old_state_machine=True, as_copy=True)


# The fixed cases: machine and commands (paths by state ids below the root).
FIXED = {
    "step-over-every-branch": ("conc", ["run-to C", "step", "next", "next", "next", "continue"]),
    "step-into-every-branch": ("conc", ["run-to C", "step", "step", "step", "step", "step", "continue"]),
    "step-out-of-the-branches": ("conc", ["run-to C", "step", "finish", "step", "continue"]),
    "step-out-from-a-branch-step": ("conc", ["run-to C", "step", "step", "finish", "continue"]),
    "back-into-a-barrier": ("conc", ["run-to B", "back", "back", "back", "back", "stop"]),
    "back-into-a-barrier-past-the-start": ("conc", ["run-to B"] + ["back"] * 5),
    "back-into-a-preemptive-state": ("prconc", ["run-to B", "back", "back", "back", "stop"]),
    "back-into-a-preemptive-state-past-the-start": ("prconc", ["run-to B"] + ["back"] * 4),
    "step-over-in-a-preemptive-state": ("prconc", ["run-to C", "step", "next", "next", "next", "continue"]),
    "stop-at-a-breakpoint": ("conc", ["break B", "start", "stop"]),
    "stop-at-a-breakpoint-in-a-library": ("lib", ["break L/LH/LZ", "start", "stop"]),
    "breakpoint-in-a-library-then-steps": ("lib", ["break L/LH", "start", "step", "step", "step", "finish",
                                                   "continue"]),
    "step-over-at-a-breakpoint-in-a-library": ("lib", ["break L/LX", "start", "step", "next", "next", "continue"]),
    "step-into-through-a-library": ("lib", ["step"] * 11 + ["continue"]),
    "step-out-of-a-library": ("lib", ["run-to L/LH/LZ", "finish", "finish", "finish"]),
    "back-into-a-library": ("lib", ["run-to B"] + ["back"] * 7),
    "run-selected-in-a-branch": ("conc", ["run-selected C/H2/Y2", "continue"]),
    "run-only-a-branch-state": ("conc", ["run-only C/H1/X1"]),
    "run-only-a-library-state": ("lib", ["run-only L"]),
    "start-from-a-state": ("conc", ["break B", "start-from C", "continue"]),
}


# ------------------------------------------------------------------------------------------------ RAFCON side


def rafcon_side(folder, libraries, commands, seed):
    """In a fresh process: load the machine, drive RAFCON's engine with `commands` (a list) or, if it is None,
    with commands chosen at random (seeded), waiting until execution comes to rest after each. Returns the
    trace."""
    import builtins
    builtins.__dict__.setdefault("_", lambda s: s)
    import rafcon.core.singleton as core
    from rafcon.core.storage import storage
    from rafcon.core.states.barrier_concurrency_state import BarrierConcurrencyState
    from rafcon.core.states.concurrency_state import ConcurrencyState
    from rafcon.core.states.container_state import ContainerState
    from rafcon.core.states.hierarchy_state import HierarchyState
    from rafcon.core.states.library_state import LibraryState
    from rafcon.core.states.preemptive_concurrency_state import PreemptiveConcurrencyState
    from rafcon.core.constants import UNIQUE_DECIDER_STATE_ID

    d.mount(libraries)
    sm = storage.load_state_machine_from_path(folder)
    core.state_machine_manager.add_state_machine(sm)
    eng = core.state_machine_execution_engine
    root = sm.root_state

    # Every state by path, library contents included.
    states = {}

    def walk(state):
        states[state.get_path()] = state
        if isinstance(state, LibraryState):
            walk(state.state_copy)
        for child in getattr(state, "states", {}).values():
            walk(child)
        if isinstance(state, ContainerState):
            # RAFCON orders a loaded container's children as the file system lists their folders (the order
            # its concurrency states start and join them in); rafcon-rs sorts them by folder name
            kids = sorted(state._states.values(), key=lambda c: os.path.basename(c.file_system_path or ""))
            if isinstance(state, BarrierConcurrencyState):
                # RAFCON indexes a barrier's sub-histories as if its decider were its first child (spec 5.12)
                kids.sort(key=lambda c: c.state_id != UNIQUE_DECIDER_STATE_ID)
            state._states = {c.state_id: c for c in kids}

    walk(root)
    concurrency = sorted(p for p, s in states.items() if isinstance(s, ConcurrencyState))

    def inside_concurrency(path):
        parts = path.split("/")
        return any("/".join(parts[:i]) in concurrency for i in range(1, len(parts)))

    def resolve(arg):
        """`C/H2/Y2` below the root; `L/*2`: the second child (in id order) of library state L's content."""
        parts = arg.split("/")
        if parts[0] == root.state_id and "/".join(parts) in states:
            return arg
        path = root.state_id
        for part in parts:
            state = states[path]
            if isinstance(state, LibraryState):
                path += "/" + state.state_copy.state_id
                state = state.state_copy
            if part.startswith("*"):
                part = sorted(state.states)[int(part[1:]) - 1]
            path += "/" + part
        return path

    def history_records():
        """The live records of the last run: (kind, call type, path, outcome) in writing order per branch."""
        out = []

        def flat(h):
            for item in h:
                kind = type(item).__name__.replace("Item", "")
                if kind == "StateMachineStart":
                    continue
                outcome = getattr(item, "outcome", None)
                out.append([kind, getattr(item, "call_type_str", "") if kind != "Concurrency" else "", item.path,
                            outcome.name if outcome is not None and kind == "Return" else None])
                for sub in getattr(item, "execution_histories", []):
                    flat(sub)

        if sm.execution_histories:
            flat(sm.execution_histories[-1])
        return out

    def threads_at_rest():
        """(at rest, holds): every state thread waits without a time limit; holds: where containers hold."""
        import threading
        holds = []
        frames = sys._current_frames()
        for t in threading.enumerate():
            # a state's thread that has started but runs no code yet is not at rest
            target = getattr(t, "_target", None)
            if getattr(target, "__name__", "") == "run_wrapper" and t.is_alive():
                f = frames.get(t.ident)
                names = []
                while f:
                    names.append(f.f_code.co_name)
                    f = f.f_back
                if "run_wrapper" not in names:
                    return False, []
        for frame in frames.values():
            stack = []
            f = frame
            while f:
                stack.append(f)
                f = f.f_back
            if not any(s.f_code.co_name == "run_wrapper" for s in stack):
                continue  # not a state's thread
            top = stack[0]
            name, file = top.f_code.co_name, os.path.basename(top.f_code.co_filename)
            waiting = file == "threading.py" and (
                (name == "wait" and top.f_locals.get("timeout") is None) or name == "_wait_for_tstate_lock")
            # ... and only where RAFCON waits for a command, a child or a preemption (not a lock in passing)
            sites = {(os.path.basename(f.f_code.co_filename), f.f_code.co_name) for f in stack}
            waiting = waiting and bool(sites & {
                ("execution_engine.py", "_wait_if_required"),
                ("execution_engine.py", "_wait_while_in_pause_or_in_step_mode"),
                ("state.py", "join"),
                ("state.py", "preemptive_wait"),
                ("preemptive_concurrency_state.py", "run"),
            })
            if file == "barrier_concurrency_state.py" and name == "run":
                # polling for its children: at rest while one of them runs and it has joined every other
                me, done = top.f_locals.get("self"), top.f_locals.get("concurrent_states_done") or {}
                kids = [s for s in me.states.values() if s.state_id != UNIQUE_DECIDER_STATE_ID]
                alive = [s.thread is not None and s.thread.is_alive() for s in kids]
                waiting = any(alive) and all(a or done.get(s.state_id) for s, a in zip(kids, alive))
            if not waiting:
                return False, []
            names = [s.f_code.co_name for s in stack]
            if "_wait_if_required" in names or "_wait_while_in_pause_or_in_step_mode" in names:
                for s in stack:
                    if s.f_code.co_name == "run" and s.f_code.co_filename.endswith("hierarchy_state.py"):
                        h = s.f_locals["self"]
                        holds.append(h.child_state.get_path() if h.child_state is not None else h.get_path())
                        break
        del threading
        return True, sorted(holds)

    def mode():
        return eng.status.execution_mode.name

    def settle():
        """Waits until execution comes to rest; the observation, or None if it does not within SETTLE s."""
        deadline = time.time() + SETTLE
        last, same = None, 0
        while time.time() < deadline:
            m = mode()
            if m in ("FINISHED", "STOPPED") and started_run[0]:
                # a stopped run ends (RAFCON's mode is FINISHED once its root has finished)
                if eng.join(SETTLE):
                    return {"mode": "FINISHED", "holds": [], "records": history_records()}
            rest, holds = threads_at_rest()
            now = (m, holds, len(history_records())) if rest else None
            if now is not None and now == last:
                same += 1
                if same >= 3:
                    return {"mode": m, "holds": holds, "records": history_records()}
            else:
                same = 0
            last = now
            time.sleep(0.01)
        return None

    rng = random.Random(seed)
    breakpoints = set()
    entered_forward = set()
    started_run = [False]
    # (a library's content root stands for its library state)
    targets = sorted(p for p, st in states.items() if p != root.state_id and not isinstance(st.parent, LibraryState))
    outside = [p for p in targets if not inside_concurrency(p)]
    # breakpoints: states a hierarchy starts (RAFCON checks breakpoints there only), outside concurrency
    breakable = [p for p in outside if isinstance(states[p].parent, HierarchyState)
                 and states[p].state_id != UNIQUE_DECIDER_STATE_ID]

    preemptive = [p for p, st in states.items() if isinstance(st, PreemptiveConcurrencyState)]

    def selected(path):
        """What run-selected runs: the outermost concurrency state on the path, else the state."""
        parts = path.split("/")
        for i in range(1, len(parts) + 1):
            if "/".join(parts[:i]) in concurrency:
                return "/".join(parts[:i])
        return path

    def choose(step, last, holds, started, stepped_back, at_breakpoint):
        """The next command for a random case (None: the case is over)."""
        m = last["mode"] if last else "STOPPED"
        if m in ("FINISHED", "STOPPED"):
            if started:
                return None
            roll = rng.random()
            if breakable and roll < 0.25 and step < 2:
                return "break " + rng.choice(breakable)
            if roll < 0.45:
                return "step"
            if roll < 0.6:
                return "run-to " + rng.choice(outside)
            if roll < 0.7:
                return "run-selected " + rng.choice(targets)
            if roll < 0.78 and not breakpoints:
                # (RAFCON pauses at a breakpoint while run-only stops it, and skips preemption handlers in the
                # state it runs)
                candidates = [p for p in targets if not any(
                    q.startswith(selected(p) + "/") or q == selected(p) for q in preemptive)]
                if candidates:
                    return "run-only " + rng.choice(candidates)
            if roll < 0.86 and breakable:
                return "start-from " + rng.choice(outside)
            return "next" if roll < 0.93 else "start"
        if step >= 30:
            return "stop" if stepped_back else "continue"
        if stepped_back:
            # RAFCON fails (internal errors) on any command once a backward step has left a container that was
            # entered forward, and on a stop while a concurrency state is re-entered: the case ends there
            # (a hold's path is that of the state held before; its container is the one above)
            left = any(not any(h.startswith(p + "/") for h in holds) for p in entered_forward)
            if left or breakpoints & set(holds):
                # (RAFCON pauses at a breakpoint when asked to step back or stop from before its state)
                return None
            if rng.random() < 0.8:
                return "back"
            return None if any(inside_concurrency(h) for h in holds) else "stop"
        if not holds:
            return "stop"
        roll = rng.random()
        if at_breakpoint:
            return "step" if roll < 0.6 else "continue" if roll < 0.9 else "stop"
        if roll < 0.35:
            return "step"
        # RAFCON loses the target of a step over / out from a container its sibling preempted (it ends
        # without a transition) and runs to the end
        held_preempted = any(states[h.rsplit("/", 1)[0]].preempted for h in holds if "/" in h)
        if roll < 0.6 and not held_preempted:
            return "next"
        if roll < 0.7 and not held_preempted:
            return "finish"
        # RAFCON ends the run when a backward step leaves a library state's content that was entered forward
        in_library = any(isinstance(states.get("/".join(h.split("/")[:i])), LibraryState)
                         for h in holds for i in range(1, len(h.split("/"))))
        # RAFCON pauses at a breakpoint when it is asked to step back from before its state
        if roll < 0.8 and not in_library and not breakpoints & set(holds):
            return "back"
        if roll < 0.85:
            candidates = [p for p in outside if p not in holds]
            if candidates:
                return "run-to " + rng.choice(candidates)
        if roll < 0.9:
            return "pause"
        return "continue" if roll < 0.97 else "stop"

    def run(command):
        word, _, arg = command.partition(" ")
        sid = sm.state_machine_id
        if word == "break":
            eng.breakpoint_manager.add_breakpoint(states[arg], arg)
            breakpoints.add(arg)
            return False
        if word == "pause":
            eng.pause()
            return True
        started = {"step": eng.step_into, "next": eng.step_over, "finish": eng.step_out, "back": eng.backward_step,
                   "stop": eng.stop}
        if word in started:
            if word in ("step", "next", "finish") and eng.finished_or_stopped():
                core.state_machine_manager.active_state_machine_id = sid
            started[word]()
        elif word == "continue":
            # `rafcon debug` continues a running machine only (RAFCON's start would start a finished one anew)
            if not eng.finished_or_stopped():
                eng.start(sid)
        elif word == "start":
            eng.start(sid)
        elif word == "start-from":
            eng.start(sid, start_state_path=arg)
        elif word == "run-to":
            eng.run_to_selected_state(arg, sid)
        elif word == "run-selected":
            eng.run_selected_state(arg, sid)
        elif word == "run-only":
            eng.run_only_selected_state(arg, sid)
        else:
            raise ValueError(command)
        return True

    trace = {"root": root.state_id, "concurrency": concurrency, "steps": []}
    last = None
    stepped_back = at_breakpoint = started = False
    step = 0
    while True:
        if commands is not None:
            if step >= len(commands):
                break
            command = commands[step]
        else:
            command = choose(step, last, last["holds"] if last else [], started, stepped_back, at_breakpoint)
            if command is None:
                break
        # paths as ids from the root, as both sides take them
        word, _, arg = command.partition(" ")
        if arg:
            command = word + " " + resolve(arg)
        step += 1
        if command == "back" and not stepped_back:
            # the containers entered forward: those execution holds in now
            entered_forward.update("/".join(h.split("/")[:i]) for h in last["holds"]
                                   for i in range(2, len(h.split("/"))))
        released = run(command)
        started = started or released
        started_run[0] = started
        if released or last is None:
            obs = settle() if released else {"mode": mode(), "holds": [], "records": history_records()}
            if obs is None:
                trace["hung"] = command
                return trace
        else:
            obs = dict(last)
        obs["command"] = command
        trace["steps"].append(obs)
        last = obs
        stepped_back = stepped_back or command == "back"
        at_breakpoint = obs["mode"] == "PAUSED" and any(
            eng.breakpoint_manager.should_pause(states.get(h)) for h in obs["holds"])
    if mode() not in ("FINISHED", "STOPPED"):
        if stepped_back:
            # (a stop may fail or pause in RAFCON there; the process ends without it)
            trace["final_skipped"] = "ended after backward steps"
            return trace
        eng.stop()
    if not eng.join(PATIENCE):
        trace["hung"] = "the end"
        return trace
    gvm = core.global_variable_manager
    trace["final"] = {
        "outcome": root.final_outcome.name if root.final_outcome else None,
        "outputs": d.plain(dict(root.output_data)),
        "gvm": d.plain({k: gvm.get_variable(k) for k in gvm.get_all_keys()}),
    }
    return trace


# ------------------------------------------------------------------------------------------------ our side


def ours_side(binary, folder, libraries, commands):
    """Replays `commands` on `rafcon debug --json`, each followed by `wait`, `status` and `history`."""
    script = []
    for c in commands:
        script.append(c)
        script.append("wait %d" % SETTLE)
        script += ["status", "history"]
    script.append("gvm")
    p = subprocess.run([binary, "debug", folder, "--json", "--log-level", "error",
                        "--library-path", "%s=%s" % (d.LIBRARY_ROOT, libraries)],
                       input="\n".join(script) + "\n", capture_output=True, text=True, timeout=PATIENCE * 4)
    lines = []
    for line in p.stdout.splitlines():
        try:
            lines.append(json.loads(line))
        except ValueError:
            return {"error": "not JSON: " + line}
    return {"lines": lines, "exit": p.returncode, "stderr": p.stderr[-2000:]}


def ours_trace(out, commands, root_id):
    """Our replies, cut per command into the observations of the RAFCON side."""
    if "error" in out:
        return out
    replies = [j for j in out["lines"] if j.get("type") in ("result", "error")]
    trace = {"steps": []}
    i = 0
    root_left = None
    for j in out["lines"]:
        if j.get("type") == "left" and j.get("path") == root_id:
            root_left = j
    for c in commands:
        reply, wait, status, history = replies[i:i + 4]
        i += 4
        step = {"command": c}
        if reply["type"] == "error":
            step["refused"] = reply["message"]
        step["mode"] = status.get("mode")
        step["holds"] = sorted(h["path"] for h in status.get("holding", []))
        step["records"] = [[r["kind"], r["call_type"], r["path"], r["outcome"]] for r in history.get("records", [])
                           if r["kind"] != "StateMachineStart"]
        trace["steps"].append(step)
    gvm = replies[i] if i < len(replies) else {}
    trace["final"] = {
        "outcome": root_left["outcome"]["name"] if root_left else None,
        "outputs": root_left["outputs"] if root_left else {},
        "gvm": gvm.get("global_variables"),
    }
    return trace


# ------------------------------------------------------------------------------------------------ comparing


def branches(records, concurrency):
    """Records grouped by branch: the path of the concurrency state's child they lie in ('' outside)."""
    conc = set(concurrency)
    out = {}
    for r in records:
        parts = r[2].split("/")
        key = ""
        for i in range(len(parts) - 1, 0, -1):
            if "/".join(parts[:i]) in conc:
                key = "/".join(parts[:i + 1])
                break
        out.setdefault(key, []).append(r)
    return out


def alike(theirs, ours):
    """One branch's records, with two differences of RAFCON's bookkeeping taken out: its Return CONTAINER record
    of a preempted container carries the outcome the container had before (None in its first run, `success`
    when a preemption handler led to an outcome; the outcome is forced to preempted afterwards), where ours
    says preempted."""
    theirs, ours = [list(r) for r in theirs], [list(r) for r in ours]
    for a, b in zip(theirs, ours):
        if a[:3] == b[:3] and a[0] == "Return" and a[1] == "CONTAINER" and b[3] == "preempted":
            a[3] = b[3]
    return theirs, ours


def compare(theirs, ours):
    """The first difference, or None."""
    if "error" in ours:
        return "rafcon debug failed: " + ours["error"]
    conc = theirs["concurrency"]
    before = None
    for n, (a, b) in enumerate(zip(theirs["steps"], ours["steps"])):
        where = "after command %d %r" % (n + 1, a["command"])
        ended = before is not None and before["mode"] == "FINISHED" and a["mode"] == "FINISHED"
        before = a
        if "refused" in b and not (ended and "not running" in b["refused"]):
            return "%s: rafcon debug refused it: %s" % (where, b["refused"])
        if a["mode"] != b["mode"]:
            return "%s: mode RAFCON %s, ours %s" % (where, a["mode"], b["mode"])
        if a["holds"] != b["holds"]:
            return "%s: holds RAFCON %s, ours %s" % (where, a["holds"], b["holds"])
        ba, bb = branches(a["records"], conc), branches(b["records"], conc)
        for key in sorted(set(ba) | set(bb)):
            ra, rb = alike(ba.get(key, []), bb.get(key, []))
            if ra != rb:
                return "%s: history of branch %r\n    RAFCON: %s\n    ours:   %s" % (where, key or "(main)", ra, rb)
    if "final_skipped" in theirs:
        return None
    fa, fb = theirs["final"], ours["final"]
    commands = [s["command"] for s in theirs["steps"]]
    if fa["outcome"] is None and (fb["outcome"] in (None, "preempted")):
        # Stepped back past the first state, or run only a state: RAFCON gives the root no outcome (nor
        # outputs), rafcon-rs ends it preempted (or, stepped back, without leaving it)
        if commands[-1] == "back" or any(c.startswith("run-only") for c in commands):
            fa = dict(fa, outcome=None, outputs={})
            fb = dict(fb, outcome=None, outputs={})
    for key in ("outcome", "outputs", "gvm"):
        if d.normalise(fa).get(key) != d.normalise(fb).get(key):
            return "at the end: %s RAFCON %s, ours %s" % (key, fa.get(key), fb.get(key))
    return None


# ------------------------------------------------------------------------------------------------ main


def run_case(name, folder, libraries, commands, seed, binary, show):
    p = subprocess.run([sys.executable, os.path.abspath(__file__), "--rafcon-side", folder, libraries,
                        json.dumps(commands), str(seed)], capture_output=True, text=True, timeout=PATIENCE * 4)
    try:
        theirs = json.loads(p.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return "error", "the RAFCON side failed: " + p.stderr[-1500:]
    if "hung" in theirs:
        return "hung", "RAFCON did not come to rest after %r" % theirs["hung"]
    commands = [s["command"] for s in theirs["steps"]]
    ours = ours_trace(ours_side(binary, folder, libraries, commands), commands, theirs["root"])
    if show:
        print("%s commands: %s" % (name, commands))
        for a, b in zip(theirs["steps"], ours.get("steps", [])):
            print("  %-22s RAFCON %-22s %s\n  %-22s ours   %-22s %s" % (
                a["command"], a["mode"], a["holds"], "", b.get("mode"), b.get("holds")))
    diff = compare(theirs, ours)
    if diff:
        return "differ", "%s\n  commands: %s" % (diff, commands)
    return "alike", None


def main():
    if len(sys.argv) == 6 and sys.argv[1] == "--rafcon-side":
        commands = json.loads(sys.argv[4])
        print(json.dumps(rafcon_side(sys.argv[2], sys.argv[3], commands, int(sys.argv[5]))), flush=True)
        os._exit(0)  # a hung RAFCON leaves threads behind that would keep the process alive
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=40, help="random cases")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rafcon", default=os.path.join(HERE, "..", "target", "debug", "rafcon"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--case", default=None, help="run only this fixed case (or 'none')")
    ap.add_argument("--show", action="store_true")
    ap.add_argument("--jobs", type=int, default=2, help="cases run at the same time")
    a = ap.parse_args()
    t0 = time.time()
    out = a.out or tempfile.mkdtemp(prefix="rafcon-differential-debug-")
    libraries = os.path.join(out, "libraries")
    names = generate_libraries(libraries)
    fixed_machine("library", os.path.join(libraries, "fix"))
    d.mount(libraries)
    cases = []
    for name, (machine, commands) in FIXED.items():
        if a.case in (None, name):
            folder = os.path.join(out, "fixed-" + name)
            fixed_machine(machine, folder)
            cases.append((name, folder, commands, 0))
    if a.case is None or a.case == "none":
        for i in range(a.count):
            seed = a.seed + i
            folder = os.path.join(out, "m%05d" % seed)
            generate(seed, folder, names)
            cases.append(("seed %d" % seed, folder, None, seed))
    counts = {"alike": 0, "differ": 0, "hung": 0, "error": 0}
    from concurrent.futures import ThreadPoolExecutor

    def one(case):
        name, folder, commands, seed = case
        return name, folder, run_case(name, folder, libraries, commands, seed, a.rafcon, a.show)

    # each case runs in its own processes: two at a time keep two cores busy
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for name, folder, (verdict, why) in pool.map(one, cases):
            counts[verdict] += 1
            if why:
                print("%s %s (%s)\n  %s" % (verdict.upper(), name, folder, why), flush=True)
    kept = out
    if a.out is None and not counts["differ"] and not counts["error"]:
        import shutil
        shutil.rmtree(out, ignore_errors=True)
        kept = "nothing kept"
    print("%d cases: %d alike, %d differ, %d failed, %d skipped because RAFCON hung; %.0f s (%s)" % (
        len(cases), counts["alike"], counts["differ"], counts["error"], counts["hung"], time.time() - t0, kept))
    return 1 if counts["differ"] or counts["error"] else 0


if __name__ == "__main__":
    sys.exit(main())
