//! Running states (spec section 5): one run's shared parts ([`RunShared`]), the root, and one activation of a
//! state of any type; what each type does is in the modules below, one concern each. Hierarchy children
//! run on their parent's thread; each branch of a concurrency state gets one OS thread.

mod backward;
mod collector;
mod concurrency;
mod container;
mod data;
mod hierarchy;
mod library;
pub(crate) mod outcome;
mod records;
pub(crate) mod scope;
mod script;
mod watchdog;

use crate::activation::Activation;
use crate::bus::lock;
use crate::context::{DeciderInfo, Previous};
use crate::control::{Controller, Gate};
use crate::editor::ScriptEditor;
use crate::events::{EventBus, EventKind, RunId};
use crate::gvm::GlobalVariableManager;
use crate::history::{History, NewRecord, RecordId, RecordKind};
use crate::host::ScriptHost;
use crate::index::{ContainerIndex, IndexCache};
use crate::options::EngineConfig;
use crate::pool::BranchPool;
use crate::ports::PortValues;
use crate::scoped::ScopedKey;
use crate::status::{CallType, LogLevel, StateStatus};
use outcome::outcome_of;
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{Outcome, OutcomeId, State, StateId, StateKind, StateMachine, StatePath, Value};
use scope::{FinalOutcomes, RunScope};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError, RwLock};
use std::thread::JoinHandle;

/// Everything one run shares between its threads: what its scripts reach too ([`RunScope`], which it
/// dereferences to), and what only the running of states needs.
pub(crate) struct RunShared {
    pub scope: Arc<RunScope>,
    pub host: Arc<dyn ScriptHost>,
    pub model_version: Arc<AtomicU64>,
    pub executed: AtomicU64,
    next_activation: AtomicU64,
    /// Prefixes of the custom entry point still to be honoured (spec 5.10.1).
    start_path: Mutex<Vec<StatePath>>,
    pool: Arc<BranchPool>,
    indices: Arc<IndexCache>,
    /// Scoped data to restore when the containers on a replayed path start (spec 5.10.2).
    replay: Mutex<FxHashMap<StatePath, Vec<(ScopedKey, Value)>>>,
    watchdog: Mutex<Option<JoinHandle<()>>>,
    done: Mutex<bool>,
    done_cond: Condvar,
    watchdog_started: AtomicBool,
}

impl std::ops::Deref for RunShared {
    type Target = RunScope;

    fn deref(&self) -> &RunScope {
        &self.scope
    }
}

/// The per-thread position in the history: the last record written by this branch.
pub(crate) struct Branch {
    pub last: Option<RecordId>,
}

/// How one activation ended.
pub(crate) struct Finished {
    pub outcome: OutcomeId,
    pub outputs: Arc<PortValues>,
    /// The state left backwards (spec 5.12): stepped back past its first child; no outcome, no outputs.
    pub backed: bool,
}

impl Finished {
    pub fn new(outcome: OutcomeId, outputs: Arc<PortValues>) -> Finished {
        Finished { outcome, outputs, backed: false }
    }
}

/// What a child needs besides its inputs and outputs.
#[derive(Default, Clone)]
pub(crate) struct Extras {
    pub decider: Option<Arc<DeciderInfo>>,
    /// `None`: the parent (or the state itself, at the root) precedes it.
    pub previous: Option<Previous>,
    /// Check the state's breakpoint before it starts: the root and concurrency branches (a hierarchy
    /// checks its children's itself, before it records their start).
    pub breakpoint: bool,
}

pub(crate) struct RunSetup {
    pub run: RunId,
    pub events: Arc<EventBus>,
    pub gvm: Arc<GlobalVariableManager>,
    pub host: Arc<dyn ScriptHost>,
    pub model: Arc<RwLock<StateMachine>>,
    pub model_version: Arc<AtomicU64>,
    pub config: EngineConfig,
    pub start_from: Option<StatePath>,
    pub script_files: Arc<FxHashMap<StatePath, PathBuf>>,
    pub pool: Arc<BranchPool>,
    pub indices: Arc<IndexCache>,
    pub editor: Arc<ScriptEditor>,
    pub controller: Arc<Controller>,
    pub replay: Vec<(StatePath, Vec<(ScopedKey, Value)>)>,
    pub final_outcomes: Arc<FinalOutcomes>,
}

impl RunShared {
    pub fn new(s: RunSetup) -> Arc<RunShared> {
        let start_path = match &s.start_from {
            Some(p) => (1..=p.len()).map(|i| StatePath(p.ids()[..i].to_vec())).collect(),
            None => Vec::new(),
        };
        let keep = s.config.in_memory_history;
        let consumer = s.config.record_consumer.clone().map(|c| (s.run, c));
        let history = (keep || consumer.is_some()).then(|| Arc::new(History::with(keep, consumer)));
        static RUNS: AtomicU64 = AtomicU64::new(1);
        let scope = Arc::new(RunScope {
            run: s.run,
            uid: RUNS.fetch_add(1, Ordering::Relaxed),
            events: s.events,
            gvm: s.gvm,
            model: s.model,
            history,
            config: s.config,
            script_files: s.script_files,
            editor: s.editor,
            controller: s.controller,
            root: Mutex::new(None),
            stop_hook: Mutex::new(None),
            final_outcomes: s.final_outcomes,
        });
        let shared = Arc::new(RunShared {
            scope,
            host: s.host,
            model_version: s.model_version,
            executed: AtomicU64::new(0),
            next_activation: AtomicU64::new(1),
            start_path: Mutex::new(start_path),
            pool: s.pool,
            indices: s.indices,
            replay: Mutex::new(s.replay.into_iter().collect()),
            watchdog: Mutex::new(None),
            done: Mutex::new(false),
            done_cond: Condvar::new(),
            watchdog_started: AtomicBool::new(false),
        });
        // Until the engine sets its own: a stop preempts the root and escalates what ignores it.
        let weak = Arc::downgrade(&shared);
        shared.set_stop_hook(Arc::new(move || {
            if let Some(me) = weak.upgrade() {
                if let Some(root) = lock(&me.root).clone() {
                    root.preempt();
                }
                me.ensure_watchdog();
            }
        }));
        shared
    }

    fn new_activation(&self, path: Arc<StatePath>, state: Arc<State>) -> Arc<Activation> {
        Activation::new(self.next_activation.fetch_add(1, Ordering::Relaxed), path, state)
    }

    /// The custom entry point's child of the container at `path`, if the path passes through it; the entry
    /// is used once (spec 5.10.1).
    fn take_custom_start(&self, path: &StatePath) -> Option<StateId> {
        let mut sp = lock(&self.start_path);
        let child = sp.iter().find(|p| p.len() == path.len() + 1 && path.is_prefix_of(p))?.last()?.clone();
        sp.retain(|p| p.len() != path.len() + 1 || !path.is_prefix_of(p));
        Some(child)
    }

    /// The current version of the container an activation runs, if the model changed since `seen`; `true` if
    /// `idx` was replaced.
    fn refresh(&self, act: &Activation, idx: &mut Arc<ContainerIndex>, seen: &mut u64) -> bool {
        let v = self.model_version.load(Ordering::Acquire);
        if v == *seen {
            return false;
        }
        *seen = v;
        let model = self.model.read().unwrap_or_else(PoisonError::into_inner);
        if let Ok(current) = model.state(&act.path)
            && !Arc::ptr_eq(current, &idx.state)
            && current.state_type() == idx.state.state_type()
        {
            *idx = self.indices.get(current);
            return true;
        }
        false
    }

    /// The breakpoint key of a state: the name of the folder it was loaded from (spec 5.11).
    fn breakpoint_key(&self, path: &StatePath) -> Option<String> {
        crate::control::breakpoint_key(self.script_files.get(path)?)
    }

    /// Creates the root's activation before the run's thread starts, so that a stop right after the start
    /// reaches it.
    pub fn create_root(&self, root: Arc<State>) {
        let path = Arc::new(StatePath::root(root.id.clone()));
        *lock(&self.root) = Some(self.new_activation(path, root));
    }

    /// Runs the root state (spec 5.2); [`RunShared::create_root`] must have been called.
    pub fn run_root(self: &Arc<Self>, root: Arc<State>, inputs: PortValues) -> (Outcome, Arc<PortValues>) {
        let act = match lock(&self.root).clone() {
            Some(a) => a,
            None => self.new_activation(Arc::new(StatePath::root(root.id.clone())), root.clone()),
        };
        let path = act.path.clone();
        let mut br = Branch { last: None };
        let inputs = Arc::new(inputs);
        self.record(
            &mut br,
            NewRecord {
                prev: None,
                kind: RecordKind::Start,
                path: path.clone(),
                state: root.clone(),
                activation: 0,
                data: Arc::new(PortValues::new()),
                scope: 0,
                changes: Vec::new(),
            },
        );
        // A root that is not a container writes its own EXECUTE records (spec 5.3).
        let own_records = !root.state_type().is_container();
        if own_records {
            let r = self.call_record(&br, &act, CallType::Execute, inputs.clone(), 0);
            self.record(&mut br, r);
        }
        // RAFCON compat (spec 4.4): a root library's content root finds no record before its own call.
        let previous = matches!(root.kind, StateKind::Library(_)).then_some(Previous::Nothing);
        let extras = Extras { decider: None, previous, breakpoint: true };
        let done = self.run_activation(&mut br, &act, None, inputs, Self::output_defaults(&root), extras);
        if done.backed {
            self.log(Some(&path), LogLevel::INFO, "stepped back past the first state: the run ends".into());
        }
        act.set_status(StateStatus::Inactive);
        self.emit(EventKind::StatusChanged { path: path.clone(), status: StateStatus::Inactive });
        let outcome = outcome_of(&root, done.outcome);
        if own_records {
            let r =
                self.return_record(&br, &act, CallType::Execute, done.outputs.clone(), outcome.clone(), 0, Vec::new());
            self.record(&mut br, r);
        }
        (outcome, done.outputs)
    }

    /// One forward run of a state of any type (spec 5.1).
    fn run_activation(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        parent: Option<&Arc<Activation>>,
        inputs: Arc<PortValues>,
        outputs: PortValues,
        extras: Extras,
    ) -> Finished {
        let state = act.state.clone();
        if extras.breakpoint {
            let container = parent.map_or(act.id, |p| p.id);
            let starting = (state.clone(), inputs.clone());
            let gate =
                self.controller.breakpoint(act, container, &act.path, || self.breakpoint_key(&act.path), starting);
            if gate != Gate::Go && act.preempted() {
                // Stopped while it held at its breakpoint: it never starts (spec 5.11).
                return Finished::new(OutcomeId::PREEMPTED, Arc::new(outputs));
            }
        }
        self.enter(act, &inputs);
        let Some((outcome, outputs)) = self.run_by_type(br, act, parent, &inputs, outputs, extras) else {
            // Stepped back past its first child (spec 5.12).
            act.set_status(StateStatus::Inactive);
            self.emit(EventKind::SteppedBack { path: act.path.clone(), state: state.clone() });
            return Finished { outcome: OutcomeId::PREEMPTED, outputs: Arc::new(PortValues::new()), backed: true };
        };
        self.leave(act, parent, outcome, outputs)
    }

    /// A state starts: counted, its status, its inputs kept (containers) and checked, `StateEntered`.
    fn enter(&self, act: &Activation, inputs: &Arc<PortValues>) {
        let state = &act.state;
        // RAFCON compat (spec 5.8): a library state does not count its own run (its `run` skips the
        // setup that increments the execution counter); its content counts.
        if !matches!(state.kind, StateKind::Library(_)) {
            self.executed.fetch_add(1, Ordering::Relaxed);
        }
        let status = if state.state_type().is_container() { StateStatus::ExecuteChildren } else { StateStatus::Active };
        act.set_status(status);
        // Scripts read a running container's inputs (`self.parent.input_data`); an execution state's are
        // not kept (that would cost every state run).
        if !state.state_type().has_script() {
            act.set_inputs(inputs);
        }
        self.check_types(state, &state.input_data_ports, inputs, "input", &act.path);
        self.emit(EventKind::StateEntered {
            activation: act.id,
            path: act.path.clone(),
            state: state.clone(),
            inputs: inputs.clone(),
        });
    }

    /// What a state of each type does between its start and its end. `None`: stepped back past its first
    /// child (spec 5.12).
    fn run_by_type(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        parent: Option<&Arc<Activation>>,
        inputs: &Arc<PortValues>,
        outputs: PortValues,
        extras: Extras,
    ) -> Option<(OutcomeId, PortValues)> {
        match &act.state.kind {
            StateKind::Execution { .. } | StateKind::Decider { .. } => {
                Some(self.run_script(act, parent, inputs, outputs, extras))
            }
            StateKind::Hierarchy(_) => self.run_hierarchy(br, act, inputs, outputs),
            StateKind::PreemptiveConcurrency(_) | StateKind::BarrierConcurrency(_) => {
                self.run_concurrency(br, act, inputs, outputs)
            }
            StateKind::Library(_) => {
                // RAFCON compat (spec 4.4): a library state writes no records of its own, so an execution
                // state as its content is preceded by what preceded the library state.
                let previous = extras.previous.or_else(|| parent.map(|p| Previous::Running(p.clone())));
                self.run_library(br, act, inputs, outputs, previous)
            }
        }
    }

    /// A state ends with `outcome`: its status, its outputs and final outcome kept, `StateLeft`, and the
    /// controller told.
    fn leave(
        &self,
        act: &Activation,
        parent: Option<&Arc<Activation>>,
        outcome: OutcomeId,
        outputs: PortValues,
    ) -> Finished {
        let state = &act.state;
        let script = state.state_type().has_script();
        act.set_status(StateStatus::WaitForNextState);
        let outputs = Arc::new(outputs);
        // Scripts ask for the final outcome (and outputs) of containers and of the root (spec 4.4); an
        // execution state's outcome comes with it as the previous sibling.
        if !script {
            act.set_outputs(&outputs);
        }
        if parent.is_none() || !script {
            self.final_outcomes.remember(&act.path, outcome_of(state, outcome));
        }
        self.emit(EventKind::StateLeft {
            activation: act.id,
            path: act.path.clone(),
            state: state.clone(),
            outcome: outcome_of(state, outcome),
            outputs: outputs.clone(),
        });
        self.controller.finished(act, parent.map(|p| p.id));
        Finished::new(outcome, outputs)
    }

    fn host_error(&self, message: &str) -> Value {
        self.host.make_error(message)
    }

    fn set_inactive(&self, a: &Activation) {
        a.set_status(StateStatus::Inactive);
        self.emit(EventKind::StatusChanged { path: a.path.clone(), status: StateStatus::Inactive });
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}
