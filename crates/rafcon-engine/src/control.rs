//! The execution controller of one engine (spec 5.10, 5.11, 5.14): the engine mode, breakpoints, and
//! where execution holds. Containers ask it at each decision point ([`Controller::gate`]) and every state
//! asks it before it starts ([`Controller::breakpoint`]); commands change the mode and release holders.
//!
//! Architecture Invariant: only containers at a decision point and states about to start are held; a
//! running script is never suspended. With the mode `STARTED` and no breakpoints every check is one
//! atomic load.

use crate::activation::Activation;
use crate::bus::lock;
use crate::events::{self, EventBus, EventKind, RunId};
use crate::ports::PortValues;
use crate::status::EngineMode;
use rafcon_model::{State, StatePath};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};

/// A breakpoint, keyed by the folder name of its state (spec 5.11).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Breakpoint {
    /// The folder name (e.g. `Count_bottles_SFZGMH`): the same in every use of a library.
    pub key: String,
    /// What to show for it (the state's name).
    pub name: String,
    pub enabled: bool,
}

/// The breakpoint key of the state whose `script.py` is `script_file`: the name of its folder.
pub(crate) fn breakpoint_key(script_file: &std::path::Path) -> Option<String> {
    Some(script_file.parent()?.file_name()?.to_string_lossy().into_owned())
}

/// A container (or a starting state) that execution holds at.
#[derive(Clone, Debug)]
pub struct Hold {
    /// The activation that waits: the container at its decision point (also at a breakpoint of its next
    /// child), or a concurrency branch or the root held at its breakpoint before it starts.
    pub(crate) waiter: u64,
    /// The container whose next child waits (step over and out start from it).
    pub(crate) container: u64,
    /// The release count when the hold began: the next command releases it.
    round: u64,
    /// The state that would run next.
    pub before: Arc<StatePath>,
    pub breakpoint: bool,
    /// At a breakpoint: the state and the inputs it starts with.
    pub starting: Option<(Arc<State>, Arc<PortValues>)>,
}

/// The one state the run selected by `run_selected_state` / `run_only_selected_state` is about.
#[derive(Clone, Debug)]
struct Selected {
    path: StatePath,
    only: bool,
}

#[derive(Default)]
struct Ctl {
    mode: EngineMode,
    run: Option<RunId>,
    /// Step over / step out / run selected: the containers (activation ids) that are to hold before their
    /// next child, one per branch that held when the command came. Each is taken off the list when it
    /// holds; once the list is empty, every container holds at its next decision point (RAFCON's emptied
    /// `run_to_states`).
    targets: Vec<u64>,
    /// Run to: hold before the state with this path.
    run_to: Option<StatePath>,
    /// The run-to state was reached: everything holds until the next command (the mode stays
    /// `RUN_TO_SELECTED_STATE`, as in RAFCON).
    reached: bool,
    selected: Option<Selected>,
    /// Bumped by every command that releases holders.
    release: u64,
    breakpoints: BTreeMap<String, Breakpoint>,
    holds: Vec<Hold>,
    /// Run only: the selected state has finished; where execution would hold next (its container's next
    /// decision point), the run is stopped instead.
    stop_at_target: bool,
}

pub(crate) struct Controller {
    st: Mutex<Ctl>,
    cond: Condvar,
    events: Arc<EventBus>,
    /// `true` while nothing can hold: mode `STARTED`, no breakpoints, no targets.
    quiet: AtomicBool,
}

/// What a decision point or a breakpoint check did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Gate {
    /// Go on without holding.
    Go,
    /// Held and released again (the container re-reads the model and decides anew).
    Released,
    /// Take back the last step (spec 5.12): the container undoes its last child.
    Back,
    /// Run only the selected state: it has finished, stop the run (the container then ends preempted).
    Stop,
}

impl Controller {
    pub fn new(events: Arc<EventBus>) -> Controller {
        Controller { st: Mutex::new(Ctl::default()), cond: Condvar::new(), events, quiet: AtomicBool::new(false) }
    }

    pub fn mode(&self) -> EngineMode {
        lock(&self.st).mode
    }

    /// Whether nothing can hold now (mode `STARTED`, no breakpoints, no targets).
    pub fn quiet(&self) -> bool {
        self.quiet.load(Ordering::Acquire)
    }

    fn update_quiet(&self, c: &Ctl) {
        let quiet = c.mode == EngineMode::Started
            && c.targets.is_empty()
            && c.run_to.is_none()
            && c.selected.is_none()
            && !c.breakpoints.values().any(|b| b.enabled);
        self.quiet.store(quiet, Ordering::Release);
    }

    fn set_mode_locked(&self, c: &mut Ctl, mode: EngineMode) {
        if c.mode != mode {
            c.mode = mode;
            events::publish(&self.events, c.run, EventKind::ModeChanged { mode });
        }
        self.update_quiet(c);
    }

    /// A new run starts in `mode` (its targets set by the caller through the other methods).
    pub fn begin_run(&self, run: RunId, mode: EngineMode) {
        let mut c = lock(&self.st);
        c.run = Some(run);
        c.targets.clear();
        c.run_to = None;
        c.selected = None;
        c.reached = false;
        c.holds.clear();
        c.stop_at_target = false;
        self.set_mode_locked(&mut c, mode);
    }

    /// The run ended (or was stopped): `mode` is `FINISHED` or `STOPPED`; everything holding is released.
    pub fn end(&self, mode: EngineMode) {
        self.stopping(mode);
        self.release();
    }

    /// Sets the final mode and forgets the targets, without releasing holders yet (a stop preempts the
    /// tree in between, so that released holders see it).
    pub fn stopping(&self, mode: EngineMode) {
        let mut c = lock(&self.st);
        c.targets.clear();
        c.run_to = None;
        c.selected = None;
        self.set_mode_locked(&mut c, mode);
    }

    /// Releases every holder.
    pub fn release(&self) {
        lock(&self.st).release += 1;
        self.cond.notify_all();
    }

    /// Releases every holder after changing the controller with `f`.
    fn command(&self, f: impl FnOnce(&mut Ctl)) {
        let mut c = lock(&self.st);
        c.reached = false;
        // A command replaces what run-(only-)selected was to do (RAFCON's commands clear `run_to_states`).
        c.stop_at_target = false;
        c.selected = None;
        f(&mut c);
        c.release += 1;
        self.update_quiet(&c);
        drop(c);
        self.cond.notify_all();
    }

    /// Resume (`start` while running): clear run-to targets, mode `STARTED`.
    pub fn resume(&self) {
        self.command(|c| {
            c.targets.clear();
            c.run_to = None;
            c.selected = None;
            self.set_mode_locked(c, EngineMode::Started);
        });
    }

    pub fn pause(&self) {
        let mut c = lock(&self.st);
        self.set_mode_locked(&mut c, EngineMode::Paused);
    }

    pub fn step_mode(&self) {
        let mut c = lock(&self.st);
        c.targets.clear();
        c.run_to = None;
        self.set_mode_locked(&mut c, EngineMode::StepMode);
    }

    /// Step into: every holder goes one state on (concurrent branches each one); all others hold at
    /// their next decision point.
    pub fn step_into(&self) {
        self.command(|c| {
            c.targets.clear();
            c.run_to = None;
            self.set_mode_locked(c, EngineMode::ForwardInto);
        });
    }

    /// Step back (spec 5.12): every container holding takes back its last child.
    pub fn step_back(&self) {
        self.command(|c| {
            c.targets.clear();
            c.run_to = None;
            self.set_mode_locked(c, EngineMode::Backward);
        });
    }

    /// The containers of the current holds, each once.
    fn holding_containers(c: &Ctl) -> Vec<u64> {
        let mut out: Vec<u64> = Vec::new();
        for h in c.holds.iter().filter(|h| h.round == c.release) {
            if !out.contains(&h.container) {
                out.push(h.container);
            }
        }
        out
    }

    /// Step over (spec 5.10): every holding container (one per concurrent branch) becomes a target: it
    /// runs its next child whole and holds again. `false` if nothing holds.
    pub fn step_over(&self) -> bool {
        let mut ok = false;
        self.command(|c| {
            let targets = Self::holding_containers(c);
            if !targets.is_empty() {
                c.targets = targets;
                c.run_to = None;
                ok = true;
                self.set_mode_locked(c, EngineMode::ForwardOver);
            }
        });
        ok
    }

    /// Step out: the parent of every holding container (`parent_of`, library-aware) becomes a target; at
    /// the root this runs to the end. `false` if nothing holds.
    pub fn step_out(&self, parent_of: impl Fn(u64) -> Option<u64>) -> bool {
        let holding = Self::holding_containers(&lock(&self.st));
        if holding.is_empty() {
            return false;
        }
        let parents: Vec<Option<u64>> = holding.into_iter().map(parent_of).collect();
        self.command(|c| {
            c.targets.clear();
            for p in parents.iter().flatten() {
                if !c.targets.contains(p) {
                    c.targets.push(*p);
                }
            }
            c.run_to = None;
            // At the root, step out is a start: RAFCON then shows STARTED.
            let mode = if parents.iter().any(Option::is_none) {
                c.targets.clear();
                EngineMode::Started
            } else {
                EngineMode::ForwardOut
            };
            self.set_mode_locked(c, mode);
        });
        true
    }

    pub fn run_to(&self, path: StatePath) {
        self.command(|c| {
            c.targets.clear();
            c.run_to = Some(path);
            self.set_mode_locked(c, EngineMode::RunToSelectedState);
        });
    }

    /// Run selected / run only: set before the run starts at `path`.
    pub fn select(&self, path: StatePath, only: bool) {
        let mut c = lock(&self.st);
        c.selected = Some(Selected { path, only });
        let mode = if only { EngineMode::RunOnlySelectedState } else { EngineMode::RunSelectedState };
        self.set_mode_locked(&mut c, mode);
    }

    /// Run only (spec 5.10): whether `child`, about to start, lies on the path to the selected state
    /// without being it. RAFCON compat: its container ends right after it (RAFCON's containers there leave
    /// without following a transition).
    pub fn run_only_above(&self, child: &StatePath) -> bool {
        if self.quiet.load(Ordering::Acquire) {
            return false;
        }
        let c = lock(&self.st);
        c.mode == EngineMode::RunOnlySelectedState
            && c.selected.as_ref().is_some_and(|s| s.only && s.path != *child && child.is_prefix_of(&s.path))
    }

    /// Where execution holds now (holds that a command released and whose threads have not woken yet are
    /// not counted).
    pub fn holds(&self) -> Vec<Hold> {
        let c = lock(&self.st);
        c.holds.iter().filter(|h| h.round == c.release).cloned().collect()
    }

    // ----------------------------------------------------------------------------------------------------
    // Breakpoints

    pub fn breakpoints(&self) -> Vec<Breakpoint> {
        lock(&self.st).breakpoints.values().cloned().collect()
    }

    pub fn add_breakpoint(&self, key: String, name: String) {
        let mut c = lock(&self.st);
        c.breakpoints.insert(key.clone(), Breakpoint { key, name, enabled: true });
        self.update_quiet(&c);
    }

    /// `false` if there was none.
    pub fn remove_breakpoint(&self, key: &str) -> bool {
        let mut c = lock(&self.st);
        let had = c.breakpoints.remove(key).is_some();
        self.update_quiet(&c);
        had
    }

    /// `false` if there is none.
    pub fn enable_breakpoint(&self, key: &str, enabled: bool) -> bool {
        let mut c = lock(&self.st);
        let found = match c.breakpoints.get_mut(key) {
            Some(b) => {
                b.enabled = enabled;
                true
            }
            None => false,
        };
        self.update_quiet(&c);
        found
    }

    pub fn clear_breakpoints(&self) {
        let mut c = lock(&self.st);
        c.breakpoints.clear();
        self.update_quiet(&c);
    }

    // ----------------------------------------------------------------------------------------------------
    // Asked by the running states

    /// A container is about to run its child `before` (spec 5.5 step 2.1, RAFCON's `handle_execution_mode`).
    /// `pass`: the container was just released by a command and decides anew: a step (into, back) is
    /// its one step, a step-over target or run-to does not hold it again.
    /// `before`: `None` if the container is about to leave on an outcome.
    ///
    /// RAFCON compat (spec 5.10): a preempted container holds too (a branch preempted by its sibling while
    /// stepping); only a stop lets everything go.
    pub fn gate(&self, container: &Arc<Activation>, before: Option<&Arc<StatePath>>, pass: bool) -> Gate {
        let before = before.unwrap_or(&container.path);
        if self.quiet.load(Ordering::Acquire) {
            return Gate::Go;
        }
        let mut c = lock(&self.st);
        let hold = match c.mode {
            EngineMode::Backward => {
                if pass {
                    return Gate::Back;
                }
                true
            }
            EngineMode::Paused | EngineMode::StepMode => true,
            EngineMode::ForwardInto => !pass,
            // Run selected: nothing holds until the selected state has finished (then the mode is
            // FORWARD_OVER).
            EngineMode::RunSelectedState | EngineMode::RunOnlySelectedState => false,
            EngineMode::ForwardOver | EngineMode::ForwardOut => {
                let hold = if pass {
                    false
                } else if let Some(i) = c.targets.iter().position(|t| *t == container.id) {
                    c.targets.remove(i);
                    true
                } else {
                    // Every target has held: so does everything else.
                    c.targets.is_empty()
                };
                if hold && c.stop_at_target {
                    c.stop_at_target = false;
                    return Gate::Stop;
                }
                hold
            }
            EngineMode::RunToSelectedState => {
                // RAFCON compat (spec 5.10): the target is reached before it starts, or, if it is a
                // container that runs already, at its next decision point.
                let at = |p: &StatePath| c.run_to.as_ref() == Some(p);
                if !c.reached && !pass && (at(before) || at(&container.path)) {
                    c.reached = true;
                }
                c.reached
            }
            _ => false,
        };
        if !hold {
            return Gate::Go;
        }
        let h = Hold {
            waiter: container.id,
            container: container.id,
            round: c.release,
            before: before.clone(),
            breakpoint: false,
            starting: None,
        };
        self.hold(c, h)
    }

    /// A state is about to start (spec 5.11): with an enabled breakpoint on `key` the engine pauses and
    /// `waiter`'s thread holds until a command. `waiter`: the activation whose thread waits (the container
    /// that is about to start `state`, or a concurrency branch or the root about to start itself);
    /// `container`: the activation id of the container whose next child `state` is.
    pub fn breakpoint(
        &self,
        waiter: &Arc<Activation>,
        container: u64,
        path: &Arc<StatePath>,
        key: impl FnOnce() -> Option<String>,
        starting: (Arc<State>, Arc<PortValues>),
    ) -> Gate {
        if self.quiet.load(Ordering::Acquire) {
            return Gate::Go;
        }
        let mut c = lock(&self.st);
        if c.breakpoints.is_empty() || c.mode == EngineMode::Stopped {
            return Gate::Go;
        }
        let Some(key) = key() else { return Gate::Go };
        if !c.breakpoints.get(&key).is_some_and(|b| b.enabled) {
            return Gate::Go;
        }
        self.set_mode_locked(&mut c, EngineMode::Paused);
        c.targets.clear();
        c.run_to = None;
        let (state, inputs) = starting;
        let h = Hold {
            waiter: waiter.id,
            container,
            round: c.release,
            before: path.clone(),
            breakpoint: true,
            starting: Some((state, inputs)),
        };
        self.hold(c, h)
    }

    /// Holds until the next command (only commands release holds: a container that its sibling preempts
    /// while stepping keeps holding, as in RAFCON; a stop is a command).
    fn hold(&self, mut c: std::sync::MutexGuard<'_, Ctl>, h: Hold) -> Gate {
        let round = h.round;
        let (state, inputs) = match &h.starting {
            Some((s, i)) => (Some(s.clone()), Some(i.clone())),
            None => (None, None),
        };
        let waiter = h.waiter;
        events::publish(
            &self.events,
            c.run,
            EventKind::Held { path: h.before.clone(), breakpoint: h.breakpoint, state, inputs },
        );
        c.holds.push(h);
        while c.release == round {
            c = self.cond.wait(c).unwrap_or_else(PoisonError::into_inner);
        }
        c.holds.retain(|x| x.waiter != waiter || x.round != round);
        Gate::Released
    }

    /// The activations that hold now (their threads wait for a command).
    pub fn holding_activations(&self) -> Vec<u64> {
        let c = lock(&self.st);
        c.holds.iter().filter(|h| h.round == c.release).map(|h| h.waiter).collect()
    }

    /// A state finished (`parent`: the activation id of the container or library state it ran in). A
    /// finished step-over target passes the target to its parent; the state selected by run-selected makes
    /// its parent hold before the next sibling, by run-only it stops the run there instead.
    ///
    /// RAFCON compat (spec 5.10): after the selected state the mode is `FORWARD_OVER` (RAFCON switches to it
    /// when the selected state starts); run-only stops at the next decision point of the selected state's
    /// container (or, if that ends first, of the one above), so a selected state that leads to the root's
    /// outcome lets the run end normally. A target passes to the parent however its container ends (RAFCON
    /// loses it when the container ends on an unconnected outcome, and then runs to the end).
    pub fn finished(&self, act: &Activation, parent: Option<u64>) {
        if self.quiet.load(Ordering::Acquire) {
            return;
        }
        let mut c = lock(&self.st);
        if let Some(i) = c.targets.iter().position(|t| *t == act.id) {
            c.targets.remove(i);
            if let Some(p) = parent
                && !c.targets.contains(&p)
            {
                c.targets.push(p);
            }
        }
        let selected = c.selected.as_ref().is_some_and(|s| s.path == *act.path);
        if !selected {
            return;
        }
        c.stop_at_target = c.selected.take().is_some_and(|s| s.only);
        c.targets = parent.into_iter().collect();
        self.set_mode_locked(&mut c, EngineMode::ForwardOver);
    }
}
