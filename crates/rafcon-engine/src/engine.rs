//! The execution engine of one state machine (spec 5.10): start, stop, mode, active states, join, events,
//! history and live edits. Several engines may run in one process, sharing the global variable manager.

use crate::activation::Activation;
use crate::bus::{Subscription, lock};
use crate::context::FinalOutcomes;
use crate::control::{Breakpoint, Controller, Hold};
use crate::dialog::Dialogs;
use crate::events::{Event, EventBus, EventKind, RunId};
use crate::gvm::GlobalVariableManager;
use crate::history::{History, RecordConsumer};
use crate::host::ScriptHost;
use crate::index::IndexCache;
use crate::pool::BranchPool;
use crate::ports::PortValues;
use crate::run::{RunSetup, RunShared};
use crate::scoped::ScopedKey;
use crate::status::{EngineMode, LogLevel, StateStatus};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{Applied, Edit, Outcome, State, StateMachine, StatePath, StateType, Value, apply};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError, RwLock, Weak};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Settings of an engine.
#[derive(Clone, Debug)]
pub struct EngineConfig {
    /// How long a preempted script may keep running before the engine asks the script host to interrupt
    /// it (and again after each further period).
    pub escalation_grace: Duration,
    /// Keep the execution history in memory (RAFCON's `IN_MEMORY_EXECUTION_HISTORY_ENABLE`, on by default).
    pub in_memory_history: bool,
    /// Receives every history record (also with the in-memory history off): the file history.
    pub record_consumer: Option<RecordConsumer>,
    /// RAFCON's `SCRIPT_RECOMPILATION_ON_STATE_EXECUTION` (on by default): each run of a state gets fresh
    /// script module globals. Off: a state's module is made once per run of the machine and its globals
    /// persist between the state's runs.
    pub recompile_scripts: bool,
    /// Log lines below this level are not published.
    pub log_level: LogLevel,
    /// Events kept for subscribers that read late.
    pub event_capacity: usize,
    /// Stack size of each concurrency branch's thread (threads are reused by later branches).
    pub branch_stack_size: usize,
    /// Stack size of the thread that runs the root.
    pub root_stack_size: usize,
    /// How often a container waiting for a missing transition re-checks the model (RAFCON: 3 s); it is
    /// also woken by every live edit.
    pub wait_recheck: Duration,
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            escalation_grace: Duration::from_secs(2),
            in_memory_history: true,
            record_consumer: None,
            recompile_scripts: true,
            log_level: LogLevel::VERBOSE,
            event_capacity: 1 << 12,
            branch_stack_size: 8 << 20,
            root_stack_size: 256 << 20,
            wait_recheck: Duration::from_secs(3),
        }
    }
}

/// How to start a run.
#[derive(Clone, Debug, Default)]
pub struct StartOptions {
    /// A custom entry point (spec 5.10.1): a path of state ids from the root, e.g. `ROOT/A/B`.
    pub start_from: Option<StatePath>,
    /// Values for the root's inputs by port name, instead of their defaults.
    pub inputs: Vec<(String, Value)>,
    /// Start from a recorded history point (spec 5.10.2): `start_from` is the recorded state; the run holds
    /// right before it (mode `RUN_TO_SELECTED_STATE`), its containers' scoped data restored.
    pub replay: Option<Replay>,
    /// How the run goes: to its end, or holding (step mode, run to, run the selected state).
    pub mode: StartMode,
}

/// How a run starts (spec 5.10): the commands that start a stopped machine.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum StartMode {
    /// Run to the end.
    #[default]
    Run,
    /// Step mode: hold before the first state.
    Step,
    /// A step into, over or out that starts the machine: hold before the first state, in that mode (RAFCON's
    /// `step_into()` etc. on a stopped machine; the next step command goes on from there).
    Stepping(Step),
    /// Hold right before the state at this path.
    RunTo(StatePath),
    /// Start at the state (or the outermost concurrency state on its path), run it, then hold before its
    /// next sibling (`only`: stop instead).
    RunSelected { path: StatePath, only: bool },
}

/// Which step command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    Into,
    Over,
    Out,
}

impl Step {
    fn mode(self) -> EngineMode {
        match self {
            Step::Into => EngineMode::ForwardInto,
            Step::Over => EngineMode::ForwardOver,
            Step::Out => EngineMode::ForwardOut,
        }
    }
}

/// The data of a history point to start from (spec 5.10.2).
#[derive(Clone, Debug, Default)]
pub struct Replay {
    /// For each container on the path: the scoped-data entries it had when it called its child on the
    /// path, written over its freshly initialised scoped data when it starts.
    pub scoped: Vec<(StatePath, Vec<(ScopedKey, Value)>)>,
    /// Hold right before the selected state (RAFCON's "start from here"); `false` runs on to the end.
    pub hold: bool,
}

/// Why a control command was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("the state machine is already running ({0})")]
    AlreadyRunning(RunId),
    #[error("the state machine is not running")]
    NotRunning,
    #[error("start path {path}: {reason}")]
    BadStartPath { path: String, reason: String },
    #[error("the root state has no input named {0:?}")]
    UnknownInput(String),
    #[error("cannot start the execution thread: {0}")]
    Thread(String),
    #[error("{0}: no state has this path")]
    UnknownState(String),
    #[error("state {0} was never saved or loaded, so it has no folder to key a breakpoint by")]
    NoBreakpointKey(String),
    #[error("there is no breakpoint on {0}")]
    NoBreakpoint(String),
    #[error("execution does not hold anywhere; pause or step first")]
    NotHolding,
    #[error("the state machine runs freely; pause it first")]
    RunsFreely,
    #[error("the state machine is stopping")]
    Stopping,
    #[error("{0} needs the state machine to be stopped")]
    NotStopped(&'static str),
    #[error("{0}")]
    Unsupported(String),
}

/// Why a live edit was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LiveEditError {
    #[error("{0}")]
    Invalid(String),
    #[error("the edit would remove or retype running state {0}")]
    BreaksRunningState(StatePath),
}

/// How a run ended.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub run: RunId,
    pub outcome: Outcome,
    /// The root's output data by name (plus `error` if the root aborted with one).
    pub outputs: Vec<(String, Value)>,
    /// Forward runs of states (containers and deciders included; a state run twice counts twice).
    pub states_executed: u64,
    /// From start until the root finished.
    pub exec_time: Duration,
}

/// A running state as `active_states` reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct ActiveState {
    pub path: StatePath,
    pub name: String,
    pub state_type: StateType,
    pub status: StateStatus,
}

struct CurrentRun {
    id: RunId,
    shared: Arc<RunShared>,
    thread: Option<JoinHandle<()>>,
    result: Option<RunResult>,
}

struct Control {
    next_run: u64,
    current: Option<CurrentRun>,
}

struct Inner {
    model: Arc<RwLock<StateMachine>>,
    model_version: Arc<AtomicU64>,
    host: Arc<dyn ScriptHost>,
    gvm: Arc<GlobalVariableManager>,
    events: Arc<EventBus>,
    config: EngineConfig,
    script_files: RwLock<Arc<FxHashMap<StatePath, PathBuf>>>,
    control: Mutex<Control>,
    controller: Arc<Controller>,
    finished: Condvar,
    pool: Arc<BranchPool>,
    indices: Arc<IndexCache>,
    edit_handler: RwLock<Option<EditHandler>>,
    library_resolver: RwLock<Option<LibraryResolver>>,
    dialogs: RwLock<Option<Arc<dyn Dialogs>>>,
    final_outcomes: Arc<FinalOutcomes>,
}

/// The engine of one state machine.
pub struct Engine {
    inner: Arc<Inner>,
}

impl Engine {
    /// An engine for `machine`, running behaviours on `host`, sharing `gvm` with the process.
    pub fn new(
        machine: StateMachine,
        host: Arc<dyn ScriptHost>,
        gvm: Arc<GlobalVariableManager>,
        config: EngineConfig,
    ) -> Engine {
        Engine::with_shared_model(Arc::new(RwLock::new(machine)), host, gvm, config)
    }

    /// An engine on a machine that others (the server) edit too. Tell it about edits made behind its back
    /// with [`Engine::notify_model_changed`], or make them through [`Engine::apply_edit`].
    pub fn with_shared_model(
        model: Arc<RwLock<StateMachine>>,
        host: Arc<dyn ScriptHost>,
        gvm: Arc<GlobalVariableManager>,
        config: EngineConfig,
    ) -> Engine {
        let events: Arc<EventBus> = Arc::new(EventBus::new(config.event_capacity));
        let controller = Arc::new(Controller::new(events.clone()));
        let stack_size = config.branch_stack_size;
        // The containers' lookup tables are made now, not when the first run needs them.
        let indices = Arc::new(IndexCache::default());
        indices.fill(&model.read().unwrap_or_else(PoisonError::into_inner).root);
        Engine {
            inner: Arc::new(Inner {
                model,
                model_version: Arc::new(AtomicU64::new(0)),
                host,
                gvm,
                events,
                config,
                script_files: RwLock::new(Arc::new(FxHashMap::default())),
                control: Mutex::new(Control { next_run: 1, current: None }),
                controller,
                finished: Condvar::new(),
                pool: Arc::new(BranchPool::new(stack_size)),
                indices,
                edit_handler: RwLock::new(None),
                library_resolver: RwLock::new(None),
                dialogs: RwLock::new(None),
                final_outcomes: Arc::default(),
            }),
        }
    }

    /// The folder each state was loaded from (the loader's `folders`): its `script.py` is named in
    /// tracebacks and `__file__`; breakpoints are keyed by folder name.
    pub fn set_state_folders(&self, folders: impl IntoIterator<Item = (StatePath, PathBuf)>) {
        let files = folders
            .into_iter()
            .map(|(p, mut f)| {
                f.push("script.py");
                (p, f)
            })
            .collect();
        *self.inner.script_files.write().unwrap_or_else(PoisonError::into_inner) = Arc::new(files);
    }

    pub fn model(&self) -> &Arc<RwLock<StateMachine>> {
        &self.inner.model
    }

    pub fn gvm(&self) -> &Arc<GlobalVariableManager> {
        &self.inner.gvm
    }

    pub fn events(&self) -> &Arc<EventBus> {
        &self.inner.events
    }

    pub fn config(&self) -> &EngineConfig {
        &self.inner.config
    }

    /// Events from `from_seq` on (0: everything still buffered). A reader that falls behind gets
    /// [`Lagged`](crate::Lagged) with the sequence number to resume from.
    pub fn subscribe(&self, from_seq: u64) -> Subscription<Event> {
        self.inner.events.subscribe(from_seq)
    }

    /// Every event from now on, none dropped (for the history writer).
    pub fn subscribe_lossless(&self) -> std::sync::mpsc::Receiver<Arc<Event>> {
        self.inner.events.subscribe_lossless()
    }

    /// A lossless reader of the events whose progress paces the output of scripts: a script that prints or
    /// logs while this reader has more than [`crate::OUTPUT_BACKLOG`] events to read waits (see
    /// [`crate::ScriptContext::output_backlog`]). For readers that must show every line.
    pub fn subscribe_paced(&self) -> crate::bus::PacedReceiver<Event> {
        self.inner.events.subscribe_paced()
    }

    pub fn mode(&self) -> EngineMode {
        self.inner.controller.mode()
    }

    /// Starts a run of the machine to its end (spec 5.2). Refused while a run is alive (use
    /// [`Engine::resume`] to go on with a paused or stepping run).
    pub fn start(&self, mut opts: StartOptions) -> Result<RunId, ControlError> {
        // A replay that holds is a run to its state; run-selected starts where it may (spec 5.10).
        if opts.mode == StartMode::Run && opts.replay.as_ref().is_some_and(|r| r.hold) {
            let Some(p) = opts.start_from.clone() else {
                return Err(ControlError::BadStartPath {
                    path: String::new(),
                    reason: "a replay needs the state to start from".into(),
                });
            };
            opts.mode = StartMode::RunTo(p);
        }
        match &mut opts.mode {
            StartMode::Run | StartMode::Step | StartMode::Stepping(_) => {}
            StartMode::RunTo(p) => self.check_path(p)?,
            StartMode::RunSelected { path, .. } => {
                self.check_path(path)?;
                *path = self.selected_start(path);
                opts.start_from = Some(path.clone());
            }
        }
        self.launch(opts)
    }

    /// Starts a run whose mode is resolved (`start` checks and completes it).
    fn launch(&self, opts: StartOptions) -> Result<RunId, ControlError> {
        let inner = &self.inner;
        let mut c = lock(&inner.control);
        if let Some(cur) = &c.current
            && cur.result.is_none()
        {
            return Err(ControlError::AlreadyRunning(cur.id));
        }
        // The previous run's thread has finished; collect it.
        if let Some(mut old) = c.current.take()
            && let Some(t) = old.thread.take()
        {
            let _ = t.join();
        }
        let root = inner.model.read().unwrap_or_else(PoisonError::into_inner).root.clone();
        if let Some(p) = &opts.start_from {
            let model = inner.model.read().unwrap_or_else(PoisonError::into_inner);
            if let Err(e) = model.state(p) {
                return Err(ControlError::BadStartPath { path: p.to_string(), reason: e.to_string() });
            }
        }
        for (name, _) in &opts.inputs {
            if root.input_data_ports.values().all(|p| &p.name != name) {
                return Err(ControlError::UnknownInput(name.clone()));
            }
        }
        let id = RunId(c.next_run);
        c.next_run += 1;
        let replay = opts.replay.as_ref().map(|r| r.scoped.clone()).unwrap_or_default();
        let shared = RunShared::new(RunSetup {
            run: id,
            events: inner.events.clone(),
            gvm: inner.gvm.clone(),
            host: inner.host.clone(),
            model: inner.model.clone(),
            model_version: inner.model_version.clone(),
            config: inner.config.clone(),
            start_from: opts.start_from.clone(),
            script_files: inner.script_files.read().unwrap_or_else(PoisonError::into_inner).clone(),
            pool: inner.pool.clone(),
            indices: inner.indices.clone(),
            editor: Arc::new(ScriptEditor {
                engine: Arc::downgrade(inner),
                handler: inner.edit_handler.read().unwrap_or_else(PoisonError::into_inner).clone(),
                resolver: inner.library_resolver.read().unwrap_or_else(PoisonError::into_inner).clone(),
                dialogs: inner.dialogs.read().unwrap_or_else(PoisonError::into_inner).clone(),
            }),
            controller: inner.controller.clone(),
            replay,
            final_outcomes: inner.final_outcomes.clone(),
        });
        shared.create_root(root.clone());
        // A script may stop its own machine (RAFCON's `state_machine_execution_engine.stop()`).
        let weak_inner = Arc::downgrade(inner);
        shared.set_stop_hook(Arc::new(move || {
            if let Some(inner) = weak_inner.upgrade() {
                let _ = stop_inner(&inner);
            }
        }));
        c.current = Some(CurrentRun { id, shared: shared.clone(), thread: None, result: None });
        let ctl = &inner.controller;
        match opts.mode.clone() {
            StartMode::Run => ctl.begin_run(id, EngineMode::Started),
            StartMode::Step => ctl.begin_run(id, EngineMode::StepMode),
            StartMode::Stepping(step) => ctl.begin_run(id, step.mode()),
            StartMode::RunTo(p) => {
                ctl.begin_run(id, EngineMode::Started);
                ctl.run_to(p);
            }
            StartMode::RunSelected { path, only } => {
                ctl.begin_run(id, EngineMode::Started);
                ctl.select(path, only);
            }
        }
        let weak = Arc::downgrade(inner);
        let thread = std::thread::Builder::new()
            .name("rafcon-run".into())
            .stack_size(inner.config.root_stack_size)
            .spawn(move || {
                let t0 = Instant::now();
                let path = Arc::new(StatePath::root(root.id.clone()));
                shared.emit(EventKind::RunStarted { root: path.clone(), start_from: opts.start_from.clone() });
                let mut inputs: PortValues = shared.root_inputs(&root, &path);
                for (name, v) in opts.inputs {
                    if let Some(p) = root.input_data_ports.values().find(|p| p.name == name) {
                        inputs.set(p.id, v);
                    }
                }
                let (outcome, outputs) = shared.run_root(root.clone(), inputs);
                let exec_time = t0.elapsed();
                shared.finish();
                let states_executed = shared.executed.load(Ordering::Relaxed);
                let finished = EventKind::RunFinished {
                    outcome: outcome.clone(),
                    states_executed,
                    exec_s: exec_time.as_secs_f64(),
                };
                let result =
                    RunResult { run: id, outcome, outputs: outputs.named_outputs(&root), states_executed, exec_time };
                // The result is stored before the run's end is announced: whoever hears of it can start anew.
                match weak.upgrade() {
                    Some(inner) => {
                        let mut c = lock(&inner.control);
                        if let Some(cur) = c.current.as_mut().filter(|r| r.id == id) {
                            cur.result = Some(result);
                        }
                        shared.emit(finished);
                        inner.controller.end(EngineMode::Finished);
                        drop(c);
                        inner.finished.notify_all();
                    }
                    None => shared.emit(finished),
                }
            });
        match thread {
            Ok(t) => {
                if let Some(cur) = c.current.as_mut() {
                    cur.thread = Some(t);
                }
                Ok(id)
            }
            Err(e) => {
                c.current = None;
                inner.controller.end(EngineMode::Stopped);
                Err(ControlError::Thread(e.to_string()))
            }
        }
    }

    /// The shared parts of the run that is alive, if any.
    fn alive(&self) -> Option<Arc<RunShared>> {
        lock(&self.inner.control).current.as_ref().filter(|r| r.result.is_none()).map(|r| r.shared.clone())
    }

    /// The run that commands may control: `None` if no run is alive; refused while a stopped run ends.
    fn controlled(&self) -> Result<Option<Arc<RunShared>>, ControlError> {
        match self.alive() {
            Some(_) if self.mode() == EngineMode::Stopped => Err(ControlError::Stopping),
            alive => Ok(alive),
        }
    }

    fn root_of(shared: &RunShared) -> Option<Arc<Activation>> {
        lock(&shared.root).clone()
    }

    /// Pauses the run (spec 5.10): containers hold at their next decision point; scripts see `paused`.
    pub fn pause(&self) -> Result<(), ControlError> {
        let shared = self.controlled()?.ok_or(ControlError::NotRunning)?;
        self.inner.controller.pause();
        if let Some(root) = Self::root_of(&shared) {
            root.set_paused(true);
        }
        Ok(())
    }

    /// Resumes a paused or stepping run: mode `STARTED`, run-to targets cleared (RAFCON's `start` while
    /// running).
    pub fn resume(&self) -> Result<(), ControlError> {
        let shared = self.controlled()?.ok_or(ControlError::NotRunning)?;
        self.inner.controller.resume();
        if let Some(root) = Self::root_of(&shared) {
            root.set_paused(false);
        }
        Ok(())
    }

    /// Step mode: hold at the next decision point; a stopped machine starts and holds before its first
    /// state. The run id if it started one.
    pub fn step_mode(&self) -> Result<Option<RunId>, ControlError> {
        match self.controlled()? {
            None => self.start(StartOptions { mode: StartMode::Step, ..StartOptions::default() }).map(Some),
            Some(_) => {
                self.inner.controller.step_mode();
                Ok(None)
            }
        }
    }

    /// A step command on a stopped machine starts it, holding before the first state.
    fn start_stepping(&self, step: Step) -> Result<Option<RunId>, ControlError> {
        self.start(StartOptions { mode: StartMode::Stepping(step), ..StartOptions::default() }).map(Some)
    }

    /// Step into: exactly one more state runs, at whatever depth; entering a container counts as the
    /// step. A stopped machine starts and holds before its first state (mode `FORWARD_INTO`).
    pub fn step_into(&self) -> Result<Option<RunId>, ControlError> {
        let Some(shared) = self.controlled()? else { return self.start_stepping(Step::Into) };
        if self.mode() == EngineMode::Started && self.holds().is_empty() {
            return Err(ControlError::RunsFreely);
        }
        self.inner.controller.step_into();
        if let Some(root) = Self::root_of(&shared) {
            root.set_paused(false);
        }
        Ok(None)
    }

    /// Step over: every holding container (one per concurrent branch) runs its next child completely and
    /// holds before the one after (if it finishes first, its parent holds). A stopped machine starts and
    /// holds before its first state.
    pub fn step_over(&self) -> Result<Option<RunId>, ControlError> {
        let Some(shared) = self.controlled()? else { return self.start_stepping(Step::Over) };
        if !self.inner.controller.step_over() {
            return Err(ControlError::NotHolding);
        }
        if let Some(root) = Self::root_of(&shared) {
            root.set_paused(false);
        }
        Ok(None)
    }

    /// Step out: run until the parent of each holding container holds at its next child (library-aware);
    /// at the root this runs to the end. A stopped machine starts and holds before its first state.
    pub fn step_out(&self) -> Result<Option<RunId>, ControlError> {
        let Some(shared) = self.controlled()? else { return self.start_stepping(Step::Out) };
        let root = Self::root_of(&shared);
        let ok = self.inner.controller.step_out(|h| root.as_ref().and_then(|r| parent_container(r, h)));
        if !ok {
            return Err(ControlError::NotHolding);
        }
        if let Some(root) = root {
            root.set_paused(false);
        }
        Ok(None)
    }

    /// Backward step (spec 5.12): the holding container takes back its last child (an execution state
    /// runs its `backward_execute`, a container is re-entered at its end), restoring the scoped data from
    /// the history; past the first state the run ends. A forward command afterwards goes on from there.
    pub fn step_back(&self) -> Result<(), ControlError> {
        let shared = self.controlled()?.ok_or(ControlError::NotRunning)?;
        if !self.inner.config.in_memory_history {
            return Err(ControlError::Unsupported("stepping backwards needs the in-memory execution history".into()));
        }
        self.inner.controller.step_back();
        if let Some(root) = Self::root_of(&shared) {
            root.set_paused(false);
        }
        Ok(())
    }

    fn check_path(&self, path: &StatePath) -> Result<(), ControlError> {
        let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner);
        model.state(path).map(|_| ()).map_err(|_| ControlError::UnknownState(path.to_string()))
    }

    /// Run to the selected state: execution holds right before it starts, and everything
    /// else at its next decision point (the mode stays `RUN_TO_SELECTED_STATE`, as in RAFCON). A stopped
    /// machine starts.
    pub fn run_to(&self, path: StatePath) -> Result<Option<RunId>, ControlError> {
        self.check_path(&path)?;
        match self.controlled()? {
            None => self.start(StartOptions { mode: StartMode::RunTo(path), ..StartOptions::default() }).map(Some),
            Some(shared) => {
                self.inner.controller.run_to(path);
                if let Some(root) = Self::root_of(&shared) {
                    root.set_paused(false);
                }
                Ok(None)
            }
        }
    }

    /// Run the selected state (`only`: and stop afterwards) — spec 5.10 `run_selected_state`: the run
    /// starts at the state (or at the outermost concurrency state on its path, which then runs whole),
    /// and afterwards holds before the next sibling.
    pub fn run_selected(&self, path: StatePath, only: bool) -> Result<RunId, ControlError> {
        if self.alive().is_some() {
            return Err(ControlError::NotStopped(if only { "run only" } else { "run selected" }));
        }
        self.start(StartOptions { mode: StartMode::RunSelected { path, only }, ..StartOptions::default() })
    }

    /// Where run-selected starts: the state, or the outermost concurrency state on its path.
    fn selected_start(&self, path: &StatePath) -> StatePath {
        let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner);
        let ids = path.ids();
        let end = (1..=ids.len())
            .find(|&i| model.state(&StatePath(ids[..i].to_vec())).is_ok_and(|s| s.state_type().is_concurrency()))
            .unwrap_or(ids.len());
        StatePath(ids[..end].to_vec())
    }

    /// Where execution holds now (several places with concurrency).
    pub fn holds(&self) -> Vec<Hold> {
        self.inner.controller.holds()
    }

    /// Whether execution has come to rest, where a debugger waits after a command: something holds, and
    /// every running branch holds (at a decision point or a breakpoint), waits without a time limit (a
    /// script in `preemptive_wait()`, a container waiting for a transition), or has ended while its
    /// siblings go on. `false` while no run is alive.
    pub fn at_rest(&self) -> bool {
        let Some(root) = self.inner.root_activation() else { return false };
        let holding = self.inner.controller.holding_activations();
        !holding.is_empty() && resting(&root, &holding, false)
    }

    /// The breakpoint key of a state: the name of the folder it was loaded from (spec 5.11).
    pub fn breakpoint_key(&self, path: &StatePath) -> Option<String> {
        let files = self.inner.script_files.read().unwrap_or_else(PoisonError::into_inner);
        crate::control::breakpoint_key(files.get(path)?)
    }

    /// Adds an enabled breakpoint on the state at `path` (it fires in every use of the same library state).
    pub fn add_breakpoint(&self, path: &StatePath) -> Result<Breakpoint, ControlError> {
        let name = {
            let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner);
            model.state(path).map_err(|_| ControlError::UnknownState(path.to_string()))?.name.clone()
        };
        let key = self.breakpoint_key(path).ok_or_else(|| ControlError::NoBreakpointKey(path.to_string()))?;
        self.inner.controller.add_breakpoint(key.clone(), name.clone());
        Ok(Breakpoint { key, name, enabled: true })
    }

    pub fn remove_breakpoint(&self, path: &StatePath) -> Result<(), ControlError> {
        let key = self.breakpoint_key(path).ok_or_else(|| ControlError::NoBreakpoint(path.to_string()))?;
        if self.inner.controller.remove_breakpoint(&key) {
            Ok(())
        } else {
            Err(ControlError::NoBreakpoint(path.to_string()))
        }
    }

    pub fn enable_breakpoint(&self, path: &StatePath, enabled: bool) -> Result<(), ControlError> {
        let key = self.breakpoint_key(path).ok_or_else(|| ControlError::NoBreakpoint(path.to_string()))?;
        if self.inner.controller.enable_breakpoint(&key, enabled) {
            Ok(())
        } else {
            Err(ControlError::NoBreakpoint(path.to_string()))
        }
    }

    pub fn clear_breakpoints(&self) {
        self.inner.controller.clear_breakpoints();
    }

    /// Every breakpoint, by key.
    pub fn breakpoints(&self) -> Vec<Breakpoint> {
        self.inner.controller.breakpoints()
    }

    /// The paths of the states a breakpoint key stands for (several for a library used several times).
    pub fn breakpoint_paths(&self, key: &str) -> Vec<StatePath> {
        let files = self.inner.script_files.read().unwrap_or_else(PoisonError::into_inner);
        let mut paths: Vec<StatePath> = files
            .iter()
            .filter(|(_, f)| crate::control::breakpoint_key(f).is_some_and(|k| k == key))
            .map(|(p, _)| p.clone())
            .collect();
        paths.sort();
        paths
    }

    /// Stops the run as RAFCON's stop does (spec 5.9, 5.10): preempts the whole tree, so preemption
    /// handlers run; scripts that ignore it are escalated after the grace period.
    pub fn stop(&self) -> Result<(), ControlError> {
        stop_inner(&self.inner)
    }

    /// Waits until the current (or last) run has finished, at most `timeout` (forever if `None`).
    pub fn join(&self, timeout: Option<Duration>) -> Option<RunResult> {
        let deadline = timeout.map(|t| Instant::now() + t);
        let mut c = lock(&self.inner.control);
        loop {
            match c.current.as_mut() {
                None => return None,
                Some(cur) if cur.result.is_some() => {
                    if let Some(t) = cur.thread.take() {
                        // The thread has published its result and is about to end.
                        drop(c);
                        let _ = t.join();
                        c = lock(&self.inner.control);
                        continue;
                    }
                    return cur.result.clone();
                }
                Some(_) => {}
            }
            match deadline {
                None => c = self.inner.finished.wait(c).unwrap_or_else(PoisonError::into_inner),
                Some(d) => {
                    let now = Instant::now();
                    if now >= d {
                        return None;
                    }
                    c = self.inner.finished.wait_timeout(c, d - now).unwrap_or_else(PoisonError::into_inner).0;
                }
            }
        }
    }

    /// The execution history of the current (or last) run, if in-memory history is on.
    pub fn history(&self) -> Option<Arc<History>> {
        lock(&self.inner.control).current.as_ref().and_then(|r| r.shared.history.clone()).filter(|h| h.keeps_records())
    }

    /// Every state currently running (depth first), with its status.
    pub fn active_states(&self) -> Vec<ActiveState> {
        self.inner.active_states()
    }

    /// Whether `edit` may be applied while the machine runs: it must be valid, and every running state must
    /// still exist afterwards with the same type (spec 5.15).
    pub fn check_live_edit(&self, edit: &Edit) -> Result<(), LiveEditError> {
        let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner).clone();
        self.inner.try_edit(&model, edit.clone()).map(|_| ())
    }

    /// Applies an edit to the (possibly running) machine: checked as [`Engine::check_live_edit`], then
    /// applied; running containers pick it up at their next decision point.
    pub fn apply_edit(&self, edit: Edit) -> Result<Applied, LiveEditError> {
        self.inner.apply_edit(edit)
    }

    /// Tells running containers that the model changed: they re-read their current version and wake from
    /// waiting for a transition.
    pub fn notify_model_changed(&self) {
        self.inner.notify_model_changed();
    }

    /// Compiles every script of the machine now, as RAFCON does when it loads a machine, so that no state's
    /// first run pays for it (compiling and checking a script text costs about half a millisecond, which
    /// showed in preemption latency). Call it after [`Engine::set_state_folders`], so that tracebacks name
    /// the files. A script that does not compile is not reported here: it fails when its state runs.
    pub fn prepare_scripts(&self) {
        let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner).clone();
        let files = self.inner.script_files.read().unwrap_or_else(PoisonError::into_inner).clone();
        model.walk(true, &mut |path, state| {
            if state.script().is_some() {
                let _ = self.inner.host.prepare(state, files.get(path).map(PathBuf::as_path));
            }
        });
    }

    /// How edits that scripts make (`self.parent.add_state(...)`) are applied, instead of
    /// [`Engine::apply_edit`]: the server routes them through its edit history, so that its clients see
    /// them. Takes effect for runs started afterwards.
    pub fn set_script_edit_handler(&self, handler: EditHandler) {
        *self.inner.edit_handler.write().unwrap_or_else(PoisonError::into_inner) = Some(handler);
    }

    /// Who answers the dialogs scripts open (the generic dialog libraries); without it, a dialog is closed
    /// unanswered with a warning in the log. Takes effect for runs started afterwards.
    pub fn set_dialogs(&self, dialogs: Arc<dyn Dialogs>) {
        *self.inner.dialogs.write().unwrap_or_else(PoisonError::into_inner) = Some(dialogs);
    }

    /// Where library states that scripts make get their content from (by library path and name).
    pub fn set_library_resolver(&self, resolver: LibraryResolver) {
        *self.inner.library_resolver.write().unwrap_or_else(PoisonError::into_inner) = Some(resolver);
    }
}

/// Applies an edit a script makes (see [`Engine::set_script_edit_handler`]).
pub type EditHandler = Arc<dyn Fn(Edit) -> Result<Applied, String> + Send + Sync>;

/// Loads a library's content and version (see [`Engine::set_library_resolver`]).
pub type LibraryResolver = Arc<dyn Fn(&str, &str) -> Result<(Arc<State>, Option<String>), String> + Send + Sync>;

impl Inner {
    fn root_activation(&self) -> Option<Arc<Activation>> {
        let c = lock(&self.control);
        let cur = c.current.as_ref().filter(|r| r.result.is_none())?;
        lock(&cur.shared.root).clone()
    }

    fn active_states(&self) -> Vec<ActiveState> {
        let Some(root) = self.root_activation() else { return Vec::new() };
        let mut all = Vec::new();
        root.walk(&mut all);
        all.into_iter()
            .map(|a| ActiveState {
                path: (*a.path).clone(),
                name: a.state.name.clone(),
                state_type: a.state.state_type(),
                status: a.status(),
            })
            .collect()
    }

    fn check_running_states(&self, after: &StateMachine) -> Result<(), LiveEditError> {
        for a in self.active_states() {
            match after.state(&a.path) {
                Ok(s) if s.state_type() == a.state_type => {}
                _ => return Err(LiveEditError::BreaksRunningState(a.path)),
            }
        }
        Ok(())
    }

    /// `model` with `edit` applied, if it is valid and keeps every running state (spec 5.15).
    fn try_edit(&self, model: &StateMachine, edit: Edit) -> Result<(StateMachine, Applied), LiveEditError> {
        let mut trial = model.clone();
        let applied = apply(&mut trial, edit).map_err(|e| LiveEditError::Invalid(e.to_string()))?;
        self.check_running_states(&trial)?;
        Ok((trial, applied))
    }

    fn apply_edit(&self, edit: Edit) -> Result<Applied, LiveEditError> {
        let mut model = self.model.write().unwrap_or_else(PoisonError::into_inner);
        let (trial, applied) = self.try_edit(&model, edit)?;
        *model = trial;
        drop(model);
        self.notify_model_changed();
        Ok(applied)
    }

    fn notify_model_changed(&self) {
        self.model_version.fetch_add(1, Ordering::AcqRel);
        self.indices.prune();
        if let Some(root) = self.root_activation() {
            root.wake();
        }
    }
}

/// How one run applies the edits its scripts make: the engine's handler if one is set, else the engine's
/// own [`Engine::apply_edit`].
pub(crate) struct ScriptEditor {
    engine: Weak<Inner>,
    handler: Option<EditHandler>,
    resolver: Option<LibraryResolver>,
    pub(crate) dialogs: Option<Arc<dyn Dialogs>>,
}

impl ScriptEditor {
    pub fn apply(&self, edit: Edit) -> Result<Applied, String> {
        if let Some(h) = &self.handler {
            return h(edit);
        }
        let inner = self.engine.upgrade().ok_or("the engine of this run is gone")?;
        inner.apply_edit(edit).map_err(|e| e.to_string())
    }

    pub fn library(&self, library_path: &str, library_name: &str) -> Result<(Arc<State>, Option<String>), String> {
        match &self.resolver {
            Some(r) => r(library_path, library_name),
            None => Err(format!("library {library_path}/{library_name}: this engine was given no library paths")),
        }
    }
}

/// Whether activation `a` is at rest (see [`Engine::at_rest`]); `in_concurrency`: it is a concurrency
/// state's child, which may have ended while its siblings go on.
fn resting(a: &Arc<Activation>, holding: &[u64], in_concurrency: bool) -> bool {
    if holding.contains(&a.id) {
        return true;
    }
    let children = a.children();
    if children.is_empty() {
        // (a branch that has ended rests once its concurrency state has its result)
        return a.resting() || (in_concurrency && a.status() == StateStatus::WaitForNextState && a.reported());
    }
    if !a.state.state_type().is_concurrency() {
        return children.iter().all(|c| resting(c, holding, false));
    }
    // The children first, then whether the concurrency state goes on (a branch marks itself reported after
    // that flag is set). A concurrency state whose children have all ended goes on itself.
    let ended = |c: &Arc<Activation>| c.status() == StateStatus::WaitForNextState && c.children().is_empty();
    children.iter().all(|c| resting(c, holding, true)) && !a.busy() && !children.iter().all(ended)
}

/// The activation id of the container above container activation `h` (through a library state to its
/// parent): step out's target.
fn parent_container(root: &Arc<Activation>, h: u64) -> Option<u64> {
    // (activation, its parent's index) in depth-first order
    let mut nodes: Vec<(Arc<Activation>, Option<usize>)> = vec![(root.clone(), None)];
    let mut i = 0;
    while i < nodes.len() {
        let children = nodes[i].0.children();
        nodes.extend(children.into_iter().map(|c| (c, Some(i))));
        i += 1;
    }
    let found = nodes.iter().position(|(a, _)| a.id == h && a.state.state_type().is_container())?;
    let mut p = nodes[found].1;
    while let Some(pi) = p {
        let a = &nodes[pi].0;
        if a.id != h && a.state.state_type().is_container() {
            return Some(a.id);
        }
        p = nodes[pi].1;
    }
    None
}

fn stop_inner(inner: &Inner) -> Result<(), ControlError> {
    let c = lock(&inner.control);
    let Some(shared) = c.current.as_ref().filter(|r| r.result.is_none()).map(|r| r.shared.clone()) else {
        return Err(ControlError::NotRunning);
    };
    // The mode first (the run's end, which sets FINISHED, can only follow the preemption), then the
    // preemption, then the release of holders, so that they see it.
    inner.controller.stopping(EngineMode::Stopped);
    drop(c);
    if let Some(root) = lock(&shared.root).clone() {
        root.preempt();
    }
    inner.controller.release();
    shared.ensure_watchdog();
    Ok(())
}

impl Drop for Engine {
    fn drop(&mut self) {
        // Stop a run that is still going and join its threads. A script stuck in a call that escalation
        // cannot interrupt would make this wait forever: after the grace period and ten seconds more the
        // run is left to end on its own.
        let _ = self.stop();
        let patience = self.inner.config.escalation_grace + Duration::from_secs(10);
        let _ = self.join(Some(patience));
    }
}
