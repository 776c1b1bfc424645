//! The execution engine of one state machine (spec 5.10): start, stop, mode, active states, join, events,
//! history and live edits. Several engines may run in one process, sharing the global variable manager.

use crate::activation::Activation;
use crate::bus::{Subscription, lock};
use crate::events::{self, Event, EventBus, EventKind, RunId};
use crate::fxhash::FxHashMap;
use crate::gvm::GlobalVariableManager;
use crate::history::{History, RecordConsumer};
use crate::host::ScriptHost;
use crate::pool::BranchPool;
use crate::ports::PortValues;
use crate::run::{RunSetup, RunShared};
use crate::scoped::ScopedKey;
use crate::status::{EngineMode, LogLevel, StateStatus};
use rafcon_model::{Applied, Edit, Outcome, StateMachine, StatePath, StateType, Value, apply};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError, RwLock};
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
    /// right before it (mode `RUN_TO_SELECTED_STATE`, then `PAUSED`), its containers' scoped data restored.
    pub replay: Option<Replay>,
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
    mode: EngineMode,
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
    finished: Condvar,
    pool: Arc<BranchPool>,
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
        let events = Arc::new(EventBus::new(config.event_capacity));
        let stack_size = config.branch_stack_size;
        Engine {
            inner: Arc::new(Inner {
                model,
                model_version: Arc::new(AtomicU64::new(0)),
                host,
                gvm,
                events,
                config,
                script_files: RwLock::new(Arc::new(FxHashMap::default())),
                control: Mutex::new(Control { mode: EngineMode::Stopped, next_run: 1, current: None }),
                finished: Condvar::new(),
                pool: Arc::new(BranchPool::new(stack_size)),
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

    pub fn mode(&self) -> EngineMode {
        lock(&self.inner.control).mode
    }

    fn set_mode(&self, c: &mut Control, mode: EngineMode) {
        if c.mode != mode {
            c.mode = mode;
            events::publish(&self.inner.events, c.current.as_ref().map(|r| r.id), EventKind::ModeChanged { mode });
        }
    }

    /// Starts a run of the machine to its end (spec 5.2). Refused while a run is alive.
    pub fn start(&self, opts: StartOptions) -> Result<RunId, ControlError> {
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
            replay: opts.replay.clone().map(|r| r.scoped).unwrap_or_default(),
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
        self.set_mode(&mut c, EngineMode::Started);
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
                shared.emit(EventKind::RunFinished {
                    outcome: outcome.clone(),
                    states_executed,
                    exec_s: exec_time.as_secs_f64(),
                });
                let result =
                    RunResult { run: id, outcome, outputs: outputs.named_outputs(&root), states_executed, exec_time };
                if let Some(inner) = weak.upgrade() {
                    let mut c = lock(&inner.control);
                    if let Some(cur) = c.current.as_mut().filter(|r| r.id == id) {
                        cur.result = Some(result);
                    }
                    if c.mode != EngineMode::Finished {
                        c.mode = EngineMode::Finished;
                        events::publish(&inner.events, Some(id), EventKind::ModeChanged { mode: EngineMode::Finished });
                    }
                    drop(c);
                    inner.finished.notify_all();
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
                self.set_mode(&mut c, EngineMode::Stopped);
                Err(ControlError::Thread(e.to_string()))
            }
        }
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

    fn root_activation(&self) -> Option<Arc<Activation>> {
        let c = lock(&self.inner.control);
        let cur = c.current.as_ref().filter(|r| r.result.is_none())?;
        lock(&cur.shared.root).clone()
    }

    /// Every state currently running (depth first), with its status.
    pub fn active_states(&self) -> Vec<ActiveState> {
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

    /// Whether `edit` may be applied while the machine runs: it must be valid, and every running state must
    /// still exist afterwards with the same type (spec 5.15).
    pub fn check_live_edit(&self, edit: &Edit) -> Result<(), LiveEditError> {
        let model = self.inner.model.read().unwrap_or_else(PoisonError::into_inner);
        let mut trial = model.clone();
        drop(model);
        apply(&mut trial, edit.clone()).map_err(|e| LiveEditError::Invalid(e.to_string()))?;
        self.check_running_states(&trial)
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

    /// Applies an edit to the (possibly running) machine: checked as [`Engine::check_live_edit`], then
    /// applied; running containers pick it up at their next decision point.
    pub fn apply_edit(&self, edit: Edit) -> Result<Applied, LiveEditError> {
        let mut model = self.inner.model.write().unwrap_or_else(PoisonError::into_inner);
        let mut trial = model.clone();
        let applied = apply(&mut trial, edit).map_err(|e| LiveEditError::Invalid(e.to_string()))?;
        self.check_running_states(&trial)?;
        *model = trial;
        drop(model);
        self.notify_model_changed();
        Ok(applied)
    }

    /// Tells running containers that the model changed: they re-read their current version and wake from
    /// waiting for a transition.
    pub fn notify_model_changed(&self) {
        self.inner.model_version.fetch_add(1, Ordering::AcqRel);
        if let Some(root) = self.root_activation() {
            root.wake();
        }
    }
}

fn stop_inner(inner: &Inner) -> Result<(), ControlError> {
    let mut c = lock(&inner.control);
    let Some((shared, run)) = c.current.as_ref().filter(|r| r.result.is_none()).map(|r| (r.shared.clone(), r.id))
    else {
        return Err(ControlError::NotRunning);
    };
    if c.mode != EngineMode::Stopped {
        c.mode = EngineMode::Stopped;
        events::publish(&inner.events, Some(run), EventKind::ModeChanged { mode: EngineMode::Stopped });
    }
    drop(c);
    if let Some(root) = lock(&shared.root).clone() {
        root.preempt();
    }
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
