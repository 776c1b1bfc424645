//! Running states (spec section 5): one run's shared parts, and the forward execution of every state type.
//! Hierarchy children run on their parent's thread; each branch of a concurrency state gets one OS thread.

use crate::EngineConfig;
use crate::activation::{Activation, Join};
use crate::bus::lock;
use crate::context::{BranchResult, DeciderInfo, FinalOutcomes, Previous, ScriptContext};
use crate::control::{Controller, Gate};
use crate::engine::ScriptEditor;
use crate::events::{self, EventBus, EventKind, RunId};
use crate::gvm::GlobalVariableManager;
use crate::history::{History, NewRecord, RecordId, RecordKind};
use crate::host::{ScriptCall, ScriptHost, ScriptOutcome};
use crate::index::{ContainerIndex, IndexCache, Target};
use crate::pool::BranchPool;
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData, ScopedKey};
use crate::status::{CallType, LogLevel, StateStatus};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{
    DataPort, DataPortId, Outcome, OutcomeId, State, StateId, StateKind, StateMachine, StatePath, Value,
};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError, RwLock};
use std::thread::JoinHandle;
use std::time::Duration;

/// Logger name of the engine's own log lines.
pub(crate) const ENGINE_LOGGER: &str = "rafcon.engine";

/// Everything one run shares between its threads.
pub(crate) struct RunShared {
    pub run: RunId,
    /// Unique among all runs of all engines of the process (script hosts key per-run data by it).
    pub uid: u64,
    pub events: Arc<EventBus>,
    pub gvm: Arc<GlobalVariableManager>,
    pub host: Arc<dyn ScriptHost>,
    pub model: Arc<RwLock<StateMachine>>,
    pub model_version: Arc<AtomicU64>,
    pub history: Option<Arc<History>>,
    pub config: EngineConfig,
    pub executed: AtomicU64,
    next_activation: AtomicU64,
    /// Prefixes of the custom entry point still to be honoured (spec 5.10.1).
    start_path: Mutex<Vec<StatePath>>,
    pub script_files: Arc<FxHashMap<StatePath, PathBuf>>,
    pool: Arc<BranchPool>,
    indices: Arc<IndexCache>,
    pub(crate) editor: Arc<ScriptEditor>,
    pub controller: Arc<Controller>,
    /// Scoped data to restore when the containers on a replayed path start (spec 5.10.2).
    replay: Mutex<FxHashMap<StatePath, Vec<(ScopedKey, Value)>>>,
    pub root: Mutex<Option<Arc<Activation>>>,
    watchdog: Mutex<Option<JoinHandle<()>>>,
    done: Mutex<bool>,
    done_cond: Condvar,
    watchdog_started: AtomicBool,
    stop_hook: Mutex<Option<Arc<dyn Fn() + Send + Sync>>>,
    /// Kept by the engine across runs (spec 4.4 `final_outcome`).
    pub final_outcomes: Arc<FinalOutcomes>,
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

/// A child a hierarchy has run, for backward steps (built from the in-memory history at the first one).
struct Done {
    act: Arc<Activation>,
    outcome: OutcomeId,
    call: Option<RecordId>,
    ret: Option<RecordId>,
}

/// Where a hierarchy's run stands: what the loop of [`RunShared::hierarchy_loop`] carries.
struct Hier {
    idx: Arc<ContainerIndex>,
    seen: u64,
    scoped: ScopedData,
    custom: Option<StateId>,
    last: Option<(Arc<Activation>, OutcomeId)>,
    /// The position of `last`'s state in `idx`, if it is a child of this version.
    last_pos: Option<u32>,
    last_error: Option<Value>,
    /// The children run and not taken back: `None` until the first backward step needs them.
    done: Option<Vec<Done>>,
    /// Re-entered backwards (spec 5.12): it first holds at its end, whatever its last child led to.
    at_end: bool,
}

/// What stepping a child back did.
enum Back {
    /// The child was taken back.
    Backed,
    /// A re-entered container went forward again, to its end.
    Forward(Finished),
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

pub(crate) fn outcome_of(state: &State, id: OutcomeId) -> Outcome {
    state.outcomes.get(&id).cloned().unwrap_or_else(|| Outcome {
        id,
        name: match id.0 {
            -1 => "aborted".into(),
            -2 => "preempted".into(),
            _ => format!("outcome {id}"),
        },
    })
}

/// RAFCON compat (spec 4.3): the returned value selects an outcome by id first (Python equality, so
/// `True` is 1 and `1.0` is 1), then by name.
pub fn outcome_for_value(state: &State, v: &Value) -> Option<OutcomeId> {
    let as_id = match v {
        Value::Int(i) => Some(*i),
        Value::Bool(b) => Some(*b as i64),
        Value::Float(f) if f.fract() == 0.0 && f.is_finite() => Some(*f as i64),
        _ => None,
    };
    if let Some(i) = as_id
        && state.outcomes.contains_key(&OutcomeId(i))
    {
        return Some(OutcomeId(i));
    }
    match v {
        Value::Str(s) => state.outcome_by_name(s).map(|o| o.id),
        _ => None,
    }
}

/// RAFCON compat (spec 5.9): RAFCON stores an error under the key `error` of a state's input or output
/// data; if the state has a port named `error`, that port gets it.
fn put_error(ports: &rafcon_model::IdMap<DataPortId, DataPort>, values: &mut PortValues, error: Value) {
    match ports.values().find(|p| p.name == "error") {
        Some(p) => {
            values.set(p.id, error.clone());
            values.error = Some(error);
        }
        None => values.error = Some(error),
    }
}

/// A `$name` default: the name of the global variable it refers to (spec 1.4).
fn gvm_reference(v: &Value) -> Option<&str> {
    match v {
        Value::Str(s) if s.len() > 1 && s.starts_with('$') => Some(&s[1..]),
        _ => None,
    }
}

/// Whether a value visibly does not fit its port's type (only logged, spec 5.4); `int` and `float` are not
/// reported as mismatching each other. Decided without allocating for the common cases: this runs for
/// every port of every state.
fn type_mismatch(v: &Value, port: &DataPort) -> bool {
    let t = port.data_type.name();
    let fits = match v {
        Value::None => true,
        _ if t == "object" => true,
        Value::Int(_) | Value::Float(_) | Value::BigInt(_) => matches!(t, "int" | "float" | "long"),
        Value::Bool(_) => matches!(t, "bool" | "int" | "float"),
        Value::Str(_) => matches!(t, "str" | "unicode" | "basestring"),
        Value::List(_) => t == "list",
        Value::Tuple(_) => t == "tuple",
        Value::Dict(_) => t == "dict",
        _ => return v.fits_type(&port.data_type) == Some(false),
    };
    !fits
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
        Arc::new(RunShared {
            run: s.run,
            uid: RUNS.fetch_add(1, Ordering::Relaxed),
            events: s.events,
            gvm: s.gvm,
            host: s.host,
            model: s.model,
            model_version: s.model_version,
            history,
            config: s.config,
            executed: AtomicU64::new(0),
            next_activation: AtomicU64::new(1),
            start_path: Mutex::new(start_path),
            script_files: s.script_files,
            pool: s.pool,
            indices: s.indices,
            editor: s.editor,
            controller: s.controller,
            replay: Mutex::new(s.replay.into_iter().collect()),
            root: Mutex::new(None),
            watchdog: Mutex::new(None),
            done: Mutex::new(false),
            done_cond: Condvar::new(),
            watchdog_started: AtomicBool::new(false),
            stop_hook: Mutex::new(None),
            final_outcomes: s.final_outcomes,
        })
    }

    pub fn emit(&self, kind: EventKind) {
        events::publish(&self.events, Some(self.run), kind);
    }

    pub fn log(&self, path: Option<&Arc<StatePath>>, level: LogLevel, message: String) {
        if level >= self.config.log_level {
            self.emit(EventKind::Log { path: path.cloned(), level, logger: ENGINE_LOGGER.into(), message });
        }
    }

    fn new_activation(&self, path: Arc<StatePath>, state: Arc<State>) -> Arc<Activation> {
        Activation::new(self.next_activation.fetch_add(1, Ordering::Relaxed), path, state)
    }

    fn record(&self, br: &mut Branch, r: NewRecord) -> Option<RecordId> {
        let h = self.history.as_ref()?;
        let id = h.push(r);
        br.last = Some(id);
        Some(id)
    }

    fn delta(&self) -> Option<Vec<ScopedChange>> {
        self.history.as_ref().map(|_| Vec::new())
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

    /// Writes the scoped data recorded for a replayed container over its fresh table (spec 5.10.2).
    fn restore_replayed(&self, path: &StatePath, scoped: &mut ScopedData, mut delta: Option<&mut Vec<ScopedChange>>) {
        let entries = {
            let mut r = lock(&self.replay);
            if r.is_empty() {
                return;
            }
            r.remove(path)
        };
        for (key, value) in entries.into_iter().flatten() {
            let writer = key.0.clone();
            scoped.write(key, value, &writer, delta.as_deref_mut());
        }
    }

    /// Starts the escalation watchdog of this run (once): it interrupts scripts that keep running longer
    /// than the grace period after their preemption.
    pub fn ensure_watchdog(self: &Arc<Self>) {
        if self.watchdog_started.swap(true, Ordering::SeqCst) {
            return;
        }
        let me = self.clone();
        let spawned = std::thread::Builder::new().name("rafcon-escalation".into()).spawn(move || me.watch());
        match spawned {
            Ok(h) => *lock(&self.watchdog) = Some(h),
            Err(e) => self.log(None, LogLevel::ERROR, format!("cannot start the escalation watchdog: {e}")),
        }
    }

    fn watch(self: &Arc<Self>) {
        let grace = self.config.escalation_grace;
        let tick = (grace / 4).clamp(Duration::from_millis(5), Duration::from_millis(100));
        let mut done = lock(&self.done);
        loop {
            if *done {
                return;
            }
            done = self.done_cond.wait_timeout(done, tick).unwrap_or_else(PoisonError::into_inner).0;
            if *done {
                return;
            }
            let root = lock(&self.root).clone();
            let Some(root) = root else { continue };
            let mut all = Vec::new();
            root.walk(&mut all);
            for a in all {
                if !a.in_script() {
                    continue;
                }
                let Some(since) = a.preempted_for() else { continue };
                let attempts = a.escalations.load(Ordering::Relaxed);
                if since < grace * (attempts + 1) {
                    continue;
                }
                a.escalations.fetch_add(1, Ordering::Relaxed);
                let offered = a.interrupt() || {
                    let ctx = ScriptContext {
                        act: a.clone(),
                        shared: self.clone(),
                        decider: None,
                        parent: None,
                        previous: None,
                    };
                    self.host.interrupt(&ctx)
                };
                let attempt = attempts + 1;
                self.emit(EventKind::Escalated { path: a.path.clone(), after_s: since.as_secs_f64(), attempt });
                // Said once, and again at attempts 2, 4, 8, …: what is known, not what was hoped for.
                if !attempt.is_power_of_two() {
                    continue;
                }
                let what = match (offered, attempt) {
                    (false, _) => "its script host cannot interrupt it".to_string(),
                    (true, 1) => "its script is being interrupted (PreemptedError)".to_string(),
                    (true, n) => format!(
                        "its script still runs after {} interrupt(s): it is blocked in a call that cannot be \
                         interrupted (or catches PreemptedError); interrupting again",
                        n - 1
                    ),
                };
                self.log(
                    Some(&a.path),
                    LogLevel::WARNING,
                    format!(
                        "state {:?} ({}) ignores preemption since {:.1} s; {what}",
                        a.state.name,
                        a.path,
                        since.as_secs_f64(),
                    ),
                );
            }
        }
    }

    /// Ends the watchdog; called once the root has finished.
    pub fn finish(&self) {
        *lock(&self.done) = true;
        self.done_cond.notify_all();
        let h = lock(&self.watchdog).take();
        if let Some(h) = h {
            let _ = h.join();
        }
    }

    // ----------------------------------------------------------------------------------------------------
    // Data (spec 5.4)

    /// The value an input starts from: its default (a library state's runtime value per its flag), with a
    /// `$name` reference resolved against the global variables.
    fn input_default(&self, state: &State, port: &DataPort, path: &Arc<StatePath>) -> Value {
        let v = match state.library() {
            Some(l) => l.effective_input_default(port),
            None => &port.default_value,
        };
        match gvm_reference(v) {
            Some(name) => match self.gvm.get(name) {
                Some(v) => v,
                None => {
                    self.log(
                        Some(path),
                        LogLevel::ERROR,
                        format!(
                            "input {:?} of state {:?} refers to global variable {name:?}, which does not exist; None is used",
                            port.name, state.name
                        ),
                    );
                    Value::None
                }
            },
            None => v.clone(),
        }
    }

    fn output_defaults(state: &State) -> PortValues {
        PortValues::from_ports(&state.output_data_ports, |p| match state.library() {
            Some(l) => l.effective_output_default(p).clone(),
            None => p.default_value.clone(),
        })
    }

    /// The root's inputs: defaults with `$` resolution (spec 5.2).
    pub fn root_inputs(&self, root: &State, path: &Arc<StatePath>) -> PortValues {
        PortValues::from_ports(&root.input_data_ports, |p| self.input_default(root, p, path))
    }

    /// A child's inputs: defaults, overridden by the newest value flowing in (spec 5.4). `pos`: the child's
    /// position in the index.
    fn child_inputs(
        &self,
        idx: &ContainerIndex,
        pos: Option<u32>,
        child: &State,
        scoped: &ScopedData,
        path: &Arc<StatePath>,
    ) -> PortValues {
        PortValues::from_ports(&child.input_data_ports, |p| {
            let sources = pos.map_or(&[][..], |pos| idx.sources_at(pos, p.id));
            let newest = sources
                .iter()
                .filter_map(|(s, k)| scoped.get_port(s, *k))
                .max_by_key(|e| e.seq)
                .filter(|e| !e.value.is_none());
            match newest {
                Some(e) => e.value.clone(),
                None => self.input_default(child, p, path),
            }
        })
    }

    /// Container start: scoped variables at their defaults, the inputs, then input → scoped variable flows.
    fn setup_scoped(
        &self,
        state: &State,
        inputs: &PortValues,
        scoped: &mut ScopedData,
        mut delta: Option<&mut Vec<ScopedChange>>,
    ) {
        let me = &state.id;
        let Some(c) = state.container() else { return };
        for sv in c.scoped_variables.values() {
            scoped.write((me.clone(), sv.id), sv.default_value.clone(), me, delta.as_deref_mut());
        }
        for (id, v) in &inputs.ports {
            scoped.write((me.clone(), *id), v.clone(), me, delta.as_deref_mut());
        }
        for f in c.data_flows.values() {
            if f.from_state == *me
                && f.to_state == *me
                && state.input_data_ports.contains_key(&f.from_key)
                && c.scoped_variables.contains_key(&f.to_key)
                && let Some(v) = inputs.get(f.from_key)
            {
                scoped.write((me.clone(), f.to_key), v.clone(), me, delta.as_deref_mut());
            }
        }
    }

    /// Writes a finished child's outputs into the scoped data (spec 5.4 "after a child finished"). `pos`: the
    /// child's position in the index.
    #[allow(clippy::too_many_arguments)]
    fn merge_outputs(
        &self,
        idx: &ContainerIndex,
        pos: Option<u32>,
        child: &State,
        outputs: &PortValues,
        scoped: &mut ScopedData,
        mut delta: Option<&mut Vec<ScopedChange>>,
        path: &Arc<StatePath>,
    ) {
        let me = &idx.state.id;
        for (id, v) in &outputs.ports {
            let Some(port) = child.output_data_ports.get(id) else { continue };
            if v.is_none() {
                self.log(
                    Some(path),
                    LogLevel::VERBOSE,
                    format!("The value of output port {:?} of state {:?} is 'None'", port.name, child.name),
                );
            } else if type_mismatch(v, port) {
                self.log(
                    Some(path),
                    LogLevel::ERROR,
                    format!(
                        "output port {:?} of state {:?} has type {} but got a value of type {}: {}",
                        port.name,
                        child.name,
                        port.data_type,
                        v.python_type_name(),
                        short_repr(v)
                    ),
                );
            }
            scoped.write((child.id.clone(), *id), v.clone(), &child.id, delta.as_deref_mut());
            for sv in pos.map_or(&[][..], |pos| idx.scoped_targets_at(pos, *id)) {
                scoped.write((me.clone(), *sv), v.clone(), &child.id, delta.as_deref_mut());
            }
        }
    }

    /// A container's outputs at its end: the newest value flowing into each output, else its initial value.
    fn container_outputs(
        &self,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        outputs: &mut PortValues,
        path: &Arc<StatePath>,
    ) {
        let state = &idx.state;
        for port in state.output_data_ports.values() {
            let newest =
                idx.own_sources(port.id).iter().filter_map(|(s, k)| scoped.get_port(s, *k)).max_by_key(|e| e.seq);
            if let Some(e) = newest {
                outputs.set(port.id, e.value.clone());
            }
        }
        self.check_types(state, &state.output_data_ports, outputs, "output", path);
    }

    fn check_types(
        &self,
        state: &State,
        ports: &rafcon_model::IdMap<DataPortId, DataPort>,
        values: &PortValues,
        what: &str,
        path: &Arc<StatePath>,
    ) {
        for (id, v) in &values.ports {
            if let Some(port) = ports.get(id)
                && type_mismatch(v, port)
            {
                self.log(
                    Some(path),
                    LogLevel::ERROR,
                    format!(
                        "{what} port {:?} of state {:?} has type {} but got a value of type {}: {}",
                        port.name,
                        state.name,
                        port.data_type,
                        v.python_type_name(),
                        short_repr(v)
                    ),
                );
            }
        }
    }

    // ----------------------------------------------------------------------------------------------------
    // Activations

    pub fn set_stop_hook(&self, hook: Arc<dyn Fn() + Send + Sync>) {
        *lock(&self.stop_hook) = Some(hook);
    }

    /// Stops the whole run as the engine's `stop` does (asked by a script).
    pub fn request_stop(self: &Arc<Self>) {
        let hook = lock(&self.stop_hook).clone();
        match hook {
            Some(h) => h(),
            None => {
                if let Some(root) = lock(&self.root).clone() {
                    root.preempt();
                }
                self.ensure_watchdog();
            }
        }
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

    fn call_record(&self, br: &Branch, act: &Activation, ct: CallType, data: Arc<PortValues>, scope: u64) -> NewRecord {
        NewRecord {
            prev: br.last,
            kind: RecordKind::Call(ct),
            path: act.path.clone(),
            state: act.state.clone(),
            activation: act.id,
            data,
            scope,
            changes: Vec::new(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn return_record(
        &self,
        br: &Branch,
        act: &Activation,
        ct: CallType,
        data: Arc<PortValues>,
        outcome: Outcome,
        scope: u64,
        changes: Vec<ScopedChange>,
    ) -> NewRecord {
        NewRecord {
            prev: br.last,
            kind: RecordKind::Return(ct, outcome.id),
            path: act.path.clone(),
            state: act.state.clone(),
            activation: act.id,
            data,
            scope,
            changes,
        }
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
        // RAFCON compat (spec 5.8): a library state does not count its own run (its `run` skips the
        // setup that increments the execution counter); its content counts.
        if !matches!(state.kind, StateKind::Library(_)) {
            self.executed.fetch_add(1, Ordering::Relaxed);
        }
        let status = if state.state_type().is_container() { StateStatus::ExecuteChildren } else { StateStatus::Active };
        act.set_status(status);
        // Scripts read a running container's inputs (`self.parent.input_data`); an execution state's are
        // not kept (that would cost every state run).
        let script = state.state_type().has_script();
        if !script {
            act.set_inputs(&inputs);
        }
        self.check_types(&state, &state.input_data_ports, &inputs, "input", &act.path);
        self.emit(EventKind::StateEntered {
            activation: act.id,
            path: act.path.clone(),
            state: state.clone(),
            inputs: inputs.clone(),
        });
        let ran = match &state.kind {
            StateKind::Execution { .. } | StateKind::Decider { .. } => {
                Some(self.run_script(act, parent, &inputs, outputs, extras))
            }
            StateKind::Hierarchy(_) => self.run_hierarchy(br, act, &inputs, outputs),
            StateKind::PreemptiveConcurrency(_) => self.run_concurrency(br, act, &inputs, outputs, false),
            StateKind::BarrierConcurrency(_) => self.run_concurrency(br, act, &inputs, outputs, true),
            StateKind::Library(_) => {
                // RAFCON compat (spec 4.4): a library state writes no records of its own, so an execution
                // state as its content is preceded by what preceded the library state.
                let previous = extras.previous.or_else(|| parent.map(|p| Previous::Running(p.clone())));
                self.run_library(br, act, &inputs, outputs, previous)
            }
        };
        let Some((outcome, outputs)) = ran else {
            // Stepped back past its first child (spec 5.12).
            act.set_status(StateStatus::Inactive);
            self.emit(EventKind::SteppedBack { path: act.path.clone(), state: state.clone() });
            return Finished { outcome: OutcomeId::PREEMPTED, outputs: Arc::new(PortValues::new()), backed: true };
        };
        act.set_status(StateStatus::WaitForNextState);
        let outputs = Arc::new(outputs);
        // Scripts ask for the final outcome (and outputs) of containers and of the root (spec 4.4); an
        // execution state's outcome comes with it as the previous sibling.
        if !script {
            act.set_outputs(&outputs);
        }
        if parent.is_none() || !script {
            self.final_outcomes.remember(&act.path, outcome_of(&state, outcome));
        }
        self.emit(EventKind::StateLeft {
            activation: act.id,
            path: act.path.clone(),
            state: state.clone(),
            outcome: outcome_of(&state, outcome),
            outputs: outputs.clone(),
        });
        self.controller.finished(act, parent.map(|p| p.id));
        Finished::new(outcome, outputs)
    }

    /// One call of the behaviour of `ctx`'s state.
    fn script_call<'a>(
        &'a self,
        ctx: &'a ScriptContext,
        inputs: &'a PortValues,
        outputs: PortValues,
    ) -> ScriptCall<'a> {
        ScriptCall {
            state: &ctx.act.state,
            path: &ctx.act.path,
            script_files: &self.script_files,
            inputs,
            outputs,
            unknown_outputs: Vec::new(),
            context: ctx,
        }
    }

    /// Execution and decider states (spec 4.2, 4.3, 5.3).
    fn run_script(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        parent: Option<&Arc<Activation>>,
        inputs: &PortValues,
        outputs: PortValues,
        extras: Extras,
    ) -> (OutcomeId, PortValues) {
        let state = &act.state;
        let ctx = ScriptContext {
            act: act.clone(),
            shared: self.clone(),
            decider: extras.decider,
            parent: parent.cloned(),
            previous: extras.previous,
        };
        let mut call = self.script_call(&ctx, inputs, outputs);
        act.set_in_script(true);
        let result = catch_unwind(AssertUnwindSafe(|| self.host.execute(&mut call)));
        act.set_in_script(false);
        act.set_interrupt(None);
        let mut outputs = std::mem::take(&mut call.outputs);
        if parent.is_none() {
            // RAFCON compat (spec 4.2): a root execution state's outputs are its script's whole dict.
            outputs.extra = std::mem::take(&mut call.unknown_outputs);
        }
        for (key, _) in &call.unknown_outputs {
            self.log(
                Some(&act.path),
                LogLevel::WARNING,
                format!("state {:?} wrote output {key:?}, which is no output port; it is ignored", state.name),
            );
        }
        let aborted = OutcomeId::ABORTED;
        let outcome = match result {
            Err(panic) => {
                let what = panic_message(&*panic);
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("the {} script host failed on state {:?}: {what}", self.host.name(), state.name),
                );
                outputs.error = Some(Value::Str(format!("RuntimeError: {what}")));
                aborted
            }
            Ok(ScriptOutcome::Failed(e)) => {
                let tb = e.traceback.as_deref().map(|t| format!("\n{t}")).unwrap_or_default();
                self.emit(EventKind::Log {
                    path: Some(act.path.clone()),
                    level: LogLevel::ERROR,
                    logger: format!("rafcon.{}", state.name),
                    message: format!("{} [{}] had an internal error: {}{tb}", state.name, act.path, e.message),
                });
                put_error(&state.output_data_ports, &mut outputs, e.value);
                aborted
            }
            Ok(_) if act.preempted() => OutcomeId::PREEMPTED,
            Ok(ScriptOutcome::Outcome(id)) if state.outcomes.contains_key(&id) => id,
            Ok(ScriptOutcome::Returned(v)) => match outcome_for_value(state, &v) {
                Some(id) => id,
                None => {
                    self.unknown_outcome(act, &v.repr());
                    aborted
                }
            },
            Ok(ScriptOutcome::Outcome(id)) => {
                self.unknown_outcome(act, &id.to_string());
                aborted
            }
            Ok(ScriptOutcome::Unknown(repr)) => {
                self.unknown_outcome(act, &repr);
                aborted
            }
        };
        self.check_types(state, &state.output_data_ports, &outputs, "output", &act.path);
        (outcome, outputs)
    }

    fn unknown_outcome(&self, act: &Arc<Activation>, repr: &str) {
        self.log(
            Some(&act.path),
            LogLevel::ERROR,
            format!("Returned outcome of {} [{}] not existing: {repr}", act.state.name, act.path),
        );
    }

    /// Library states (spec 5.8): the content runs on this thread with the same inputs and outputs.
    fn run_library(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        mut outputs: PortValues,
        previous: Option<Previous>,
    ) -> Option<(OutcomeId, PortValues)> {
        let Some(content) = act.state.library().and_then(|l| l.content.clone()) else {
            let reference = act.state.library().map(|l| l.reference()).unwrap_or_default();
            self.log(
                Some(&act.path),
                LogLevel::ERROR,
                format!("library {reference} of state {:?} is not loaded", act.state.name),
            );
            outputs.error = Some(self.host_error(&format!("library {reference} is not loaded")));
            return Some((OutcomeId::ABORTED, outputs));
        };
        let path = Arc::new(act.path.child(&content.id));
        // RAFCON compat (spec 5.8): the content shares the library state's run id.
        let inner = Activation::new(act.id, path, content);
        act.join_child(&inner, Join::Inherit);
        let done = self.run_activation(
            br,
            &inner,
            Some(act),
            inputs.clone(),
            outputs,
            Extras { previous, ..Extras::default() },
        );
        act.leave_child(&inner);
        inner.set_status(StateStatus::Inactive);
        if done.backed {
            return None;
        }
        let outputs = Arc::try_unwrap(done.outputs).unwrap_or_else(|a| (*a).clone());
        Some((done.outcome, outputs))
    }

    fn host_error(&self, message: &str) -> Value {
        self.host.make_error(message)
    }

    fn set_inactive(&self, a: &Activation) {
        a.set_status(StateStatus::Inactive);
        self.emit(EventKind::StatusChanged { path: a.path.clone(), status: StateStatus::Inactive });
    }

    /// Hierarchy states (spec 5.5). `None`: stepped back past the first child (spec 5.12).
    fn run_hierarchy(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        outputs: PortValues,
    ) -> Option<(OutcomeId, PortValues)> {
        let seen = self.model_version.load(Ordering::Acquire);
        let idx = self.indices.get(&act.state);
        let mut scoped = ScopedData::with_capacity(scoped_capacity(&act.state));
        let mut delta = self.delta();
        self.setup_scoped(&act.state, inputs, &mut scoped, delta.as_mut());
        self.restore_replayed(&act.path, &mut scoped, delta.as_mut());
        let mut call = self.call_record(br, act, CallType::Container, inputs.clone(), act.id);
        call.changes = delta.take().unwrap_or_default();
        self.record(br, call);
        let custom = self.take_custom_start(&act.path);
        let h =
            Hier { idx, seen, scoped, custom, last: None, last_pos: None, last_error: None, done: None, at_end: false };
        self.hierarchy_loop(br, act, h, outputs)
    }

    /// The children a hierarchy run has run and not taken back, built from the history when first needed.
    fn done_list<'h>(&self, h: &'h mut Hier, scope: u64) -> &'h mut Vec<Done> {
        h.done.get_or_insert_with(|| match &self.history {
            Some(hist) => Self::done_from_history(hist, scope),
            None => Vec::new(),
        })
    }

    fn done_from_history(hist: &History, scope: u64) -> Vec<Done> {
        hist.executed_children(scope)
            .into_iter()
            .filter_map(|(call, ret)| {
                let ret = ret?;
                let outcome = ret.outcome()?.id;
                Some(Done {
                    act: Activation::new(call.activation, call.path.clone(), call.state.clone()),
                    outcome,
                    call: Some(call.id),
                    ret: Some(ret.id),
                })
            })
            .collect()
    }

    /// The decision loop of a hierarchy (spec 5.5 step 2), from wherever `h` stands.
    fn hierarchy_loop(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        mut h: Hier,
        mut outputs: PortValues,
    ) -> Option<(OutcomeId, PortValues)> {
        let mut waiting_logged = false;
        // Set when the controller released this container from a hold: it decides anew.
        let mut released = false;
        // The child whose breakpoint held and was released: it starts without holding again.
        let mut breakpoint_passed: Option<Arc<StatePath>> = None;
        let final_outcome: OutcomeId = loop {
            if std::mem::take(&mut h.at_end) && self.controller.gate(act, None, false) == Gate::Released {
                // Re-entered backwards: held at its end (RAFCON's container without a next child).
                released = true;
                continue;
            }
            if self.refresh(act, &mut h.idx, &mut h.seen) {
                // Positions are those of the index they came from.
                h.last_pos = h.last.as_ref().and_then(|(prev, _)| h.idx.position(&prev.state.id));
            }
            let target = match (&h.custom, &h.last) {
                (Some(c), _) => Some(h.idx.position(c).map_or_else(|| Target::Stranger(c.clone()), Target::Child)),
                (None, None) => h.idx.start().cloned(),
                (None, Some((prev, oc))) => match h.last_pos {
                    Some(pos) => h.idx.transition_at(pos, *oc).cloned(),
                    None => h.idx.transition(&prev.state.id, *oc).cloned(),
                },
            };
            // RAFCON's `handle_execution_mode` (spec 5.10): pause, stepping, run-to and backward steps
            // happen here, before the next child (leaving on an outcome is no step, except backwards);
            // after a hold the successor is chosen anew, so edits made meanwhile take effect.
            let child_path = match &target {
                Some(Target::Child(pos)) => Some(Arc::new(act.path.child(&h.idx.child_at(*pos).id))),
                Some(Target::Stranger(id)) => Some(Arc::new(act.path.child(id))),
                _ => None,
            };
            // (Released at its end, where a re-entered container holds, it may step back from there.)
            let decide = child_path.is_some() || (matches!(target, Some(Target::Outcome(_))) && released);
            if decide {
                match self.controller.gate(act, child_path.as_ref(), released) {
                    Gate::Released => {
                        released = true;
                        continue;
                    }
                    // RAFCON compat (spec 5.5 step 2.4): a preempted container does not step back; it goes
                    // on as preempted (its preemption handler, or its end).
                    Gate::Back if act.preempted() => {}
                    Gate::Back => {
                        released = false;
                        breakpoint_passed = None;
                        if !self.step_back(br, act, &mut h) {
                            return self.leave_backwards(act);
                        }
                        continue;
                    }
                    Gate::Stop => {
                        // Run only the selected state: it is done, the run stops here.
                        self.request_stop();
                    }
                    Gate::Go => {}
                }
            }
            released = false;
            let (child_pos, child_id) = match target {
                Some(Target::Outcome(o)) => break o,
                Some(Target::Child(pos)) => (Some(pos), h.idx.child_at(pos).id.clone()),
                Some(Target::Stranger(id)) => (None, id),
                Some(Target::Nowhere) | None => {
                    match &h.last {
                        Some((_, oc)) if act.preempted() || oc.is_reserved() => {
                            break if *oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED };
                        }
                        _ if act.preempted() => break OutcomeId::PREEMPTED,
                        _ => {}
                    }
                    if !waiting_logged {
                        waiting_logged = true;
                        let what = match &h.last {
                            None => "it has no start state".to_string(),
                            Some((prev, oc)) => format!("outcome {oc} of child {:?} is not connected", prev.state.name),
                        };
                        self.log(
                            Some(&act.path),
                            LogLevel::WARNING,
                            format!("state {:?} waits for a transition: {what}", act.state.name),
                        );
                    }
                    if act.wait_for_change(self.config.wait_recheck) {
                        break OutcomeId::PREEMPTED;
                    }
                    continue;
                }
            };
            waiting_logged = false;
            let child = child_pos.map(|pos| h.idx.child_at(pos).clone());
            let child_path = child_path.unwrap_or_else(|| Arc::new(act.path.child(&child_id)));
            let mut child_inputs = match &child {
                Some(child) => self.child_inputs(&h.idx, child_pos, child, &h.scoped, &child_path),
                None => PortValues::new(),
            };
            // RAFCON compat (spec 5.9): the error of an aborted child goes to the next child only.
            if let (Some(e), Some(child)) = (&h.last_error, &child) {
                put_error(&child.input_data_ports, &mut child_inputs, e.clone());
            }
            let child_inputs = Arc::new(child_inputs);
            // RAFCON compat (spec 5.11): a breakpoint holds after the decision point, before the preemption
            // check, so that a stop there ends the container before the child starts.
            if let Some(child) = &child
                && breakpoint_passed.as_ref() != Some(&child_path)
            {
                let starting = (child.clone(), child_inputs.clone());
                let key = || self.breakpoint_key(&child_path);
                if self.controller.breakpoint(act, act.id, &child_path, key, starting) != Gate::Go {
                    released = true;
                    breakpoint_passed = Some(child_path);
                    continue;
                }
            }
            breakpoint_passed = None;
            // Preemption check (spec 5.5 step 2.4): a preempted container only goes on along `-2`
            // transitions (preemption handlers).
            let handler = h.last.as_ref().is_some_and(|(_, oc)| *oc == OutcomeId::PREEMPTED);
            if act.preempted() && !handler {
                break OutcomeId::PREEMPTED;
            }
            let Some(child) = child else {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!(
                        "state {:?} has a transition to {child_id:?}, which is not one of its children",
                        act.state.name
                    ),
                );
                break OutcomeId::ABORTED;
            };
            h.custom = None;
            let child_act = self.new_activation(child_path, child.clone());
            if !act.join_child(&child_act, if handler { Join::Handler } else { Join::Normal }) {
                break OutcomeId::PREEMPTED;
            }
            let previous = Some(match &h.last {
                Some((p, oc)) => Previous::Finished(p.clone(), *oc),
                None => Previous::Running(act.clone()),
            });
            if let Some((prev, _)) = &h.last {
                self.set_inactive(prev);
            }
            let r = self.call_record(br, &child_act, CallType::Execute, child_inputs.clone(), act.id);
            let call = self.record(br, r);
            let run_only_above = self.controller.run_only_above(&child_act.path);
            let done = self.run_activation(
                br,
                &child_act,
                Some(act),
                child_inputs,
                Self::output_defaults(&child),
                Extras { previous, ..Extras::default() },
            );
            act.leave_child(&child_act);
            if done.backed {
                // The child stepped back past its own first child: this container goes on backwards.
                if let (Some(hist), Some(c)) = (&self.history, call) {
                    hist.mark_undone(&[c]);
                }
                let done = self.done_list(&mut h, act.id);
                let Some(prev) = done.last().map(|d| (d.act.clone(), d.outcome)) else {
                    return self.leave_backwards(act);
                };
                h.last_pos = h.idx.position(&prev.0.state.id);
                h.last = Some(prev);
                h.last_error = None;
                continue;
            }
            if run_only_above {
                // RAFCON compat (spec 5.10): run only: the selected state below has run; this container
                // leaves right after its child on the path, without taking its outputs (nor recording its
                // return), and the run stops.
                h.last = Some((child_act, done.outcome));
                self.request_stop();
                break OutcomeId::PREEMPTED;
            }
            self.child_finished(br, act, &mut h, child_act, child_pos, call, done);
        };
        if let Some((prev, _)) = &h.last {
            self.set_inactive(prev);
        }
        if let Some(e) = h.last_error {
            put_error(&act.state.output_data_ports, &mut outputs, e);
        }
        self.container_outputs(&h.idx, &h.scoped, &mut outputs, &act.path);
        let final_outcome = if act.preempted() { OutcomeId::PREEMPTED } else { final_outcome };
        let outputs_arc = Arc::new(outputs);
        let r = self.return_record(
            br,
            act,
            CallType::Container,
            outputs_arc.clone(),
            outcome_of(&act.state, final_outcome),
            act.id,
            Vec::new(),
        );
        self.record(br, r);
        Some((final_outcome, Arc::try_unwrap(outputs_arc).unwrap_or_else(|a| (*a).clone())))
    }

    /// A hierarchy stepped back past its first child leaves backwards (spec 5.12): its Call CONTAINER
    /// record is taken back too; no outcome, no outputs.
    fn leave_backwards(&self, act: &Activation) -> Option<(OutcomeId, PortValues)> {
        if let Some(hist) = &self.history
            && let Some(c) = hist.container_call(act.id)
        {
            hist.mark_undone(&[c.id]);
        }
        None
    }

    /// A child of a hierarchy finished: its outputs go into the scoped data, its `Return EXECUTE` is
    /// written, and it becomes the state whose outcome selects the next.
    #[allow(clippy::too_many_arguments)]
    fn child_finished(
        &self,
        br: &mut Branch,
        act: &Arc<Activation>,
        h: &mut Hier,
        child_act: Arc<Activation>,
        pos: Option<u32>,
        call: Option<RecordId>,
        done: Finished,
    ) {
        let child = child_act.state.clone();
        h.last_error = if done.outcome == OutcomeId::ABORTED { done.outputs.error.clone() } else { None };
        let mut delta = self.delta();
        self.merge_outputs(&h.idx, pos, &child, &done.outputs, &mut h.scoped, delta.as_mut(), &child_act.path);
        let r = self.return_record(
            br,
            &child_act,
            CallType::Execute,
            done.outputs.clone(),
            outcome_of(&child, done.outcome),
            act.id,
            delta.unwrap_or_default(),
        );
        let ret = self.record(br, r);
        if let Some(list) = h.done.as_mut() {
            list.push(Done { act: child_act.clone(), outcome: done.outcome, call, ret });
        }
        h.last = Some((child_act, done.outcome));
        h.last_pos = pos;
    }

    // ----------------------------------------------------------------------------------------------------
    // Backward steps (spec 5.12)

    /// One backward step of a hierarchy at its decision point: its last child is taken back. `false`: it
    /// had none left (or took back its first), so it leaves backwards too.
    fn step_back(self: &Arc<Self>, br: &mut Branch, act: &Arc<Activation>, h: &mut Hier) -> bool {
        let Some(hist) = self.history.clone().filter(|h| h.keeps_records()) else {
            self.log(
                Some(&act.path),
                LogLevel::ERROR,
                "stepping backwards needs the in-memory execution history".into(),
            );
            return true;
        };
        let Some(d) = self.done_list(h, act.id).pop() else { return false };
        if let Some((prev, _)) = &h.last {
            self.set_inactive(prev);
        }
        let ret = d.ret.and_then(|id| hist.get(id));
        if let Some(r) = &ret {
            hist.mark_undone(&[r.id]);
        }
        // RAFCON compat (spec 5.12): the child runs backwards on the scoped data its Return EXECUTE record
        // holds (as it was after the child ran); then the data is restored to what it was before.
        let child = Activation::new(d.act.id, d.act.path.clone(), d.act.state.clone());
        act.join_child(&child, Join::Normal);
        let back = self.run_back(br, act, &h.idx, &h.scoped, &child);
        act.leave_child(&child);
        if let Some(r) = &ret {
            h.scoped.revert(&r.changes);
        }
        match back {
            Back::Backed => {
                if let Some(c) = d.call {
                    hist.mark_undone(&[c]);
                }
                let list = self.done_list(h, act.id);
                let last = list.last().map(|d| (d.act.clone(), d.outcome));
                h.last_pos = last.as_ref().and_then(|(a, _)| h.idx.position(&a.state.id));
                h.last = last;
                h.last_error = None;
                h.custom = None;
                h.last.is_some()
            }
            Back::Forward(done) => {
                let pos = h.idx.position(&child.state.id);
                self.child_finished(br, act, h, child, pos, d.call, done);
                true
            }
        }
    }

    /// Runs a finished child of `parent` backwards: an execution state's `backward_execute` (RAFCON compat:
    /// with inputs computed from `scoped` and its output defaults), a container re-entered at its end to
    /// step back through its children (a concurrency state in every branch at once). `child` is a new
    /// activation of the child (with the id of its finished one), joined to `parent` by the caller, so that
    /// it is seen running from the start.
    fn run_back(
        self: &Arc<Self>,
        br: &mut Branch,
        parent: &Arc<Activation>,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        child: &Arc<Activation>,
    ) -> Back {
        let state = child.state.clone();
        let inputs = || self.child_inputs(idx, idx.position(&state.id), &state, scoped, &child.path);
        match &state.kind {
            StateKind::Execution { .. } | StateKind::Decider { .. } => {
                child.set_status(StateStatus::Active);
                self.backward_script(child, parent, &inputs(), Self::output_defaults(&state));
                child.set_status(StateStatus::Inactive);
                Back::Backed
            }
            StateKind::Hierarchy(_) => self.reenter(br, parent, child),
            StateKind::PreemptiveConcurrency(_) | StateKind::BarrierConcurrency(_) => {
                self.reenter_concurrency(br, parent, child)
            }
            StateKind::Library(lib) => {
                let Some(content) = lib.content.clone() else { return Back::Backed };
                // The library state is re-entered with its content (they share the activation id).
                child.set_status(StateStatus::Active);
                let inner = Activation::new(child.id, Arc::new(child.path.child(&content.id)), content.clone());
                child.join_child(&inner, Join::Inherit);
                let back = match &content.kind {
                    StateKind::Hierarchy(_) => self.reenter(br, child, &inner),
                    StateKind::PreemptiveConcurrency(_) | StateKind::BarrierConcurrency(_) => {
                        self.reenter_concurrency(br, child, &inner)
                    }
                    _ => {
                        self.backward_script(&inner, child, &inputs(), Self::output_defaults(&state));
                        Back::Backed
                    }
                };
                child.leave_child(&inner);
                match back {
                    Back::Backed => {
                        child.set_status(StateStatus::Inactive);
                        self.emit(EventKind::SteppedBack { path: child.path.clone(), state: state.clone() });
                        Back::Backed
                    }
                    Back::Forward(done) => {
                        self.left_again(child, parent, &done);
                        Back::Forward(done)
                    }
                }
            }
        }
    }

    /// A re-entered state that went forward again to its end: it is left as after a forward run.
    fn left_again(&self, act: &Activation, parent: &Activation, done: &Finished) {
        act.set_status(StateStatus::WaitForNextState);
        self.emit(EventKind::StateLeft {
            activation: act.id,
            path: act.path.clone(),
            state: act.state.clone(),
            outcome: outcome_of(&act.state, done.outcome),
            outputs: done.outputs.clone(),
        });
        self.controller.finished(act, Some(parent.id));
    }

    /// `backward_execute` of an execution state, if it has one.
    fn backward_script(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        parent: &Arc<Activation>,
        inputs: &PortValues,
        outputs: PortValues,
    ) {
        let state = &act.state;
        if self.host.has_backward(state) {
            let ctx = ScriptContext {
                act: act.clone(),
                shared: self.clone(),
                decider: None,
                parent: Some(parent.clone()),
                previous: None,
            };
            let mut call = self.script_call(&ctx, inputs, outputs);
            let result = catch_unwind(AssertUnwindSafe(|| self.host.backward_execute(&mut call)));
            let failed = match result {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(e.message),
                Err(p) => Some(panic_message(&*p)),
            };
            if let Some(e) = failed {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("backward_execute of {} [{}] failed: {e}", state.name, act.path),
                );
            }
        }
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: state.clone() });
    }

    /// Re-enters a finished hierarchy backwards (`act`: its new activation, joined to `parent`): its scoped
    /// data and children as they were at its end, holding at its decision point, from where it steps back
    /// (or, on a forward command, runs on).
    fn reenter(self: &Arc<Self>, br: &mut Branch, parent: &Arc<Activation>, act: &Arc<Activation>) -> Back {
        let Some(hist) = self.history.clone() else { return Back::Backed };
        act.set_status(StateStatus::ExecuteChildren);
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
        let scoped = match hist.container_return(act.id) {
            Some(ret) => {
                hist.mark_undone(&[ret.id]);
                hist.scoped_data_at(act.id, ret.id)
            }
            None => ScopedData::new(),
        };
        let done = Self::done_from_history(&hist, act.id);
        let last = done.last().map(|d| (d.act.clone(), d.outcome));
        let idx = self.indices.get(&act.state);
        let last_pos = last.as_ref().and_then(|(a, _)| idx.position(&a.state.id));
        let h = Hier {
            idx,
            seen: self.model_version.load(Ordering::Acquire),
            scoped,
            custom: None,
            last,
            last_pos,
            last_error: None,
            done: Some(done),
            at_end: true,
        };
        let result = self.hierarchy_loop(br, act, h, Self::output_defaults(&act.state));
        match result {
            None => {
                act.set_status(StateStatus::Inactive);
                self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
                Back::Backed
            }
            Some((outcome, outputs)) => {
                let done = Finished::new(outcome, Arc::new(outputs));
                self.left_again(act, parent, &done);
                Back::Forward(done)
            }
        }
    }

    /// Re-enters a finished concurrency state backwards (spec 5.12): its scoped data as at its end, and every
    /// branch run backwards on its own thread, as RAFCON does: an execution state at once, a container
    /// re-entered at its end, where it holds; each further backward step then takes back one state per
    /// branch. Once every branch is taken back, the concurrency state is left backwards. A forward command
    /// meanwhile lets the holding branches go on to their end, runs the branches taken back again, and ends
    /// the concurrency state as after a forward run (RAFCON fails there with an internal error).
    fn reenter_concurrency(self: &Arc<Self>, br: &mut Branch, parent: &Arc<Activation>, act: &Arc<Activation>) -> Back {
        let Some(hist) = self.history.clone() else { return Back::Backed };
        let barrier = matches!(act.state.kind, StateKind::BarrierConcurrency(_));
        act.set_status(StateStatus::ExecuteChildren);
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
        let end = match hist.container_return(act.id) {
            Some(ret) => {
                hist.mark_undone(&[ret.id]);
                Arc::new(hist.scoped_data_at(act.id, ret.id))
            }
            None => Arc::new(ScopedData::new()),
        };
        let idx = self.indices.get(&act.state);
        let branches = hist.executed_children(act.id);
        let mut jobs = Vec::with_capacity(branches.len());
        for (call, ret) in &branches {
            if let Some(r) = ret {
                hist.mark_undone(&[r.id]);
            }
            // Joined now, so that the branch is seen running before its thread starts.
            let child = Activation::new(call.activation, call.path.clone(), call.state.clone());
            act.join_child(&child, Join::Inherit);
            let (me, c, parent, idx, end) = (self.clone(), child.clone(), act.clone(), idx.clone(), end.clone());
            let run = move |cbr: &mut Branch| match me.run_back(cbr, &parent, &idx, &end, &c) {
                Back::Backed => {
                    // Taken back: it waits for the others, like a finished branch.
                    c.set_status(StateStatus::WaitForNextState);
                    Finished { outcome: OutcomeId::PREEMPTED, outputs: Arc::default(), backed: true }
                }
                Back::Forward(done) => done,
            };
            let first = ret.as_ref().map_or(call.id, |r| r.id);
            jobs.push(BranchJob { act: child, first: Some(first), run: Box::new(run) });
        }
        let n = jobs.len();
        let reentered: Vec<Arc<Activation>> = jobs.iter().map(|j| j.act.clone()).collect();
        let collector = self.spawn_branches(act, jobs, barrier);
        // Joined as in a forward run: a branch taken back loses its Call EXECUTE record then.
        let mut results: Vec<Option<BranchDone>> = (0..n).map(|_| None).collect();
        for _ in 0..n {
            let (i, done) = collector.take();
            if done.0.backed {
                act.leave_child(&reentered[i]);
                hist.mark_undone(&[branches[i].0.id]);
            }
            results[i] = Some(done);
        }
        let order = collector.order();
        let backed = |r: &Option<BranchDone>| r.as_ref().is_none_or(|(f, _)| f.backed);
        let conc = hist.concurrency_record(act.id);
        if results.iter().all(backed) {
            let call = hist.container_call(act.id);
            let ids: Vec<RecordId> = conc.into_iter().chain(call.map(|c| c.id)).collect();
            hist.mark_undone(&ids);
            act.set_status(StateStatus::Inactive);
            self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
            return Back::Backed;
        }

        // Forward again: from the scoped data the concurrency state started with.
        let scoped = match hist.container_call(act.id) {
            Some(call) => hist.scoped_data_at(act.id, call.id),
            None => ScopedData::new(),
        };
        let mut children = Vec::with_capacity(branches.len());
        let mut again = Vec::new();
        let mut again_at = Vec::new();
        for (i, (call, _)) in branches.iter().enumerate() {
            let state = call.state.clone();
            let pos = idx.position(&state.id).unwrap_or(0);
            if !backed(&results[i]) {
                children.push(BranchChild { state, pos, act: reentered[i].clone(), first: Some(call.id) });
                continue;
            }
            let path = call.path.clone();
            let inputs = Arc::new(self.child_inputs(&idx, Some(pos), &state, &scoped, &path));
            let child_act = self.new_activation(path, state.clone());
            act.join_child(&child_act, Join::Inherit);
            let mut cbr = Branch { last: results[i].as_ref().and_then(|(_, l)| *l) };
            let r = self.call_record(&cbr, &child_act, CallType::Execute, inputs.clone(), act.id);
            self.record(&mut cbr, r);
            again.push(self.forward_job(act, &child_act, inputs, cbr.last));
            again_at.push(i);
            children.push(BranchChild { state, pos, act: child_act, first: cbr.last });
        }
        if !barrier {
            // A branch has finished already: those that run again are preempted at once.
            let acts: Vec<Arc<Activation>> = again.iter().map(|j| j.act.clone()).collect();
            Activation::preempt_all(&acts);
        }
        let again_n = again.len();
        let again_collector = self.spawn_branches(act, again, true);
        again_collector.wait_count(again_n);
        // Every result in one collector, those that went on first.
        let all = Arc::new(Collector::new(n, barrier, act.clone()));
        let went_on: Vec<usize> = order.into_iter().filter(|&i| !backed(&results[i])).collect();
        for i in went_on {
            if let Some((done, last)) = results[i].take() {
                all.put(i, done, last, None);
            }
        }
        for _ in 0..again_n {
            let (k, (done, last)) = again_collector.take();
            all.put(again_at[k], done, last, None);
        }
        let mut cbr = Branch { last: conc };
        let outputs = Self::output_defaults(&act.state);
        let Some((outcome, outputs)) =
            self.finish_concurrency(&mut cbr, act, idx, scoped, &children, &all, outputs, barrier)
        else {
            return Back::Backed;
        };
        br.last = cbr.last;
        let done = Finished::new(outcome, Arc::new(outputs));
        self.left_again(act, parent, &done);
        Back::Forward(done)
    }

    // ----------------------------------------------------------------------------------------------------
    // Concurrency

    /// Preemptive (spec 5.6) and barrier (spec 5.7) concurrency states. `None`: a branch stepped back past
    /// its first state (spec 5.12).
    fn run_concurrency(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        outputs: PortValues,
        barrier: bool,
    ) -> Option<(OutcomeId, PortValues)> {
        let idx = self.indices.get(&act.state);
        let mut scoped = ScopedData::with_capacity(scoped_capacity(&act.state));
        let mut delta = self.delta();
        self.setup_scoped(&act.state, inputs, &mut scoped, delta.as_mut());
        self.restore_replayed(&act.path, &mut scoped, delta.as_mut());
        let mut call = self.call_record(br, act, CallType::Container, inputs.clone(), act.id);
        call.changes = delta.take().unwrap_or_default();
        self.record(br, call);
        let conc = self.record(
            br,
            NewRecord {
                prev: br.last,
                kind: RecordKind::Concurrency(Vec::new()),
                path: act.path.clone(),
                state: act.state.clone(),
                activation: act.id,
                data: Arc::new(PortValues::new()),
                scope: 0,
                changes: Vec::new(),
            },
        );

        // Every child (the decider waits) gets its inputs and its Call EXECUTE record, then its thread.
        let mut children = Vec::new();
        let mut jobs = Vec::new();
        for (pos, child) in idx.children().iter().enumerate() {
            if barrier && child.id.is_decider() {
                continue;
            }
            let path = Arc::new(act.path.child(&child.id));
            let child_inputs = Arc::new(self.child_inputs(&idx, Some(pos as u32), child, &scoped, &path));
            let child_act = self.new_activation(path, child.clone());
            act.join_child(&child_act, Join::Inherit);
            let mut cbr = Branch { last: conc };
            let r = self.call_record(&cbr, &child_act, CallType::Execute, child_inputs.clone(), act.id);
            self.record(&mut cbr, r);
            jobs.push(self.forward_job(act, &child_act, child_inputs, cbr.last));
            children.push(BranchChild { state: child.clone(), pos: pos as u32, act: child_act, first: cbr.last });
        }
        if let (Some(h), Some(c)) = (&self.history, conc) {
            h.set_branches(c, children.iter().filter_map(|ch| Some((ch.state.id.clone(), ch.first?))).collect());
        }
        if !barrier {
            // The siblings will be preempted: the watchdog that escalates ignored preemptions is started
            // now, so that starting its thread does not delay them.
            self.ensure_watchdog();
        }
        let acts: Vec<Arc<Activation>> = jobs.iter().map(|j| j.act.clone()).collect();
        let collector = self.spawn_branches(act, jobs, barrier);
        if !barrier && !acts.is_empty() {
            // The first to finish preempts all its siblings (spec 5.6 step 3).
            collector.wait_count(1);
            Activation::preempt_all(&acts);
        }
        br.last = conc;
        self.finish_concurrency(br, act, idx, scoped, &children, &collector, outputs, barrier)
    }

    /// A branch's forward run, as a job for [`RunShared::run_branches`].
    fn forward_job(
        self: &Arc<Self>,
        parent: &Arc<Activation>,
        child: &Arc<Activation>,
        inputs: Arc<PortValues>,
        first: Option<RecordId>,
    ) -> BranchJob {
        let (me, parent, c) = (self.clone(), parent.clone(), child.clone());
        let run = move |cbr: &mut Branch| {
            let outputs = Self::output_defaults(&c.state);
            let extras = Extras { breakpoint: true, ..Extras::default() };
            me.run_activation(cbr, &c, Some(&parent), inputs, outputs, extras)
        };
        BranchJob { act: child.clone(), first, run: Box::new(run) }
    }

    /// Runs every job on its own thread; they report to the collector returned (by job index), from which
    /// concurrency state `owner` takes them as they finish (`arrival`) or in job order.
    fn spawn_branches(
        self: &Arc<Self>,
        owner: &Arc<Activation>,
        jobs: Vec<BranchJob>,
        arrival: bool,
    ) -> Arc<Collector> {
        let collector = Arc::new(Collector::new(jobs.len(), arrival, owner.clone()));
        for (i, job) in jobs.into_iter().enumerate() {
            let BranchJob { act, first, run } = job;
            let slot = Slot { collector: collector.clone(), index: i, act: act.clone(), first, done: false };
            let me = self.clone();
            let path = act.path.clone();
            let spawned = self.pool.spawn(move || {
                let mut slot = slot;
                let mut cbr = Branch { last: first };
                let done = catch_unwind(AssertUnwindSafe(|| run(&mut cbr))).unwrap_or_else(|p| {
                    me.log(Some(&path), LogLevel::ERROR, format!("internal error in branch: {}", panic_message(&*p)));
                    Finished::new(OutcomeId::ABORTED, Arc::new(PortValues::new()))
                });
                slot.put(done, cbr.last);
            });
            if let Err(e) = spawned {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("cannot start a thread for state {:?}: {e}", act.state.name),
                );
                let mut out = Self::output_defaults(&act.state);
                out.error = Some(self.host_error(&format!("cannot start a thread: {e}")));
                collector.put(i, Finished::new(OutcomeId::ABORTED, Arc::new(out)), first, None);
            }
        }
        collector
    }

    /// The end of a concurrency state's run: each child is joined as RAFCON joins it (barrier: as they
    /// finish; preemptive: in child order) — INACTIVE, Return EXECUTE into its sub-history, outputs
    /// merged —, then the finisher (preemptive) or the decider (barrier) decides the outcome; the outputs,
    /// and Return CONTAINER. `None`: a branch stepped back past its first state, so the concurrency state
    /// leaves backwards (as RAFCON, all its records are taken back; the other branches are not run
    /// backwards).
    #[allow(clippy::too_many_arguments)]
    fn finish_concurrency(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        mut idx: Arc<ContainerIndex>,
        mut scoped: ScopedData,
        children: &[BranchChild],
        collector: &Collector,
        mut outputs: PortValues,
        barrier: bool,
    ) -> Option<(OutcomeId, PortValues)> {
        let mut seen = self.model_version.load(Ordering::Acquire);
        let n = children.len();
        let mut branch_results = Vec::with_capacity(n);
        let mut finished: Vec<Option<Finished>> = (0..n).map(|_| None).collect();
        let mut backed = false;
        if self.controller.quiet() {
            // Nobody watches the run step by step: one wake-up for all the results instead of one each.
            collector.wait_count(n);
        }
        for _ in 0..n {
            let (i, (done, last)) = collector.take();
            let ch = &children[i];
            act.leave_child(&ch.act);
            self.set_inactive(&ch.act);
            if done.backed || backed {
                backed = true;
                continue;
            }
            let mut d = self.delta();
            self.merge_outputs(&idx, Some(ch.pos), &ch.state, &done.outputs, &mut scoped, d.as_mut(), &ch.act.path);
            let mut cbr = Branch { last };
            let r = self.return_record(
                &cbr,
                &ch.act,
                CallType::Execute,
                done.outputs.clone(),
                outcome_of(&ch.state, done.outcome),
                act.id,
                d.unwrap_or_default(),
            );
            self.record(&mut cbr, r);
            branch_results.push(BranchResult {
                state_id: ch.state.id.clone(),
                name: ch.state.name.clone(),
                outcome: outcome_of(&ch.state, done.outcome),
                error: done.outputs.error.clone(),
            });
            finished[i] = Some(done);
        }
        if backed {
            if let Some(hist) = &self.history
                && let Some(call) = hist.container_call(act.id)
            {
                hist.mark_undone_below(&act.path, call.id);
            }
            return None;
        }
        let order = collector.order();
        let mut delta = self.delta();

        // Who decides: the finisher (preemptive) or the decider (barrier).
        let decided: Option<(StateId, OutcomeId, Option<Value>)> = if barrier {
            if act.preempted() {
                None
            } else if let Some(decider) = idx.state.child(&rafcon_model::StateId::decider()).cloned() {
                let path = Arc::new(act.path.child(&decider.id));
                // Order of the decider's view: the order the children finished in.
                let info = Arc::new(DeciderInfo { results: branch_results });
                let dinputs = Arc::new(self.child_inputs(&idx, idx.position(&decider.id), &decider, &scoped, &path));
                let dact = self.new_activation(path, decider.clone());
                if act.join_child(&dact, Join::Normal) {
                    let done = self.run_activation(
                        br,
                        &dact,
                        Some(act),
                        dinputs,
                        Self::output_defaults(&decider),
                        Extras { decider: Some(info), ..Extras::default() },
                    );
                    act.leave_child(&dact);
                    self.merge_outputs(
                        &idx,
                        idx.position(&decider.id),
                        &decider,
                        &done.outputs,
                        &mut scoped,
                        delta.as_mut(),
                        &dact.path,
                    );
                    self.set_inactive(&dact);
                    Some((decider.id.clone(), done.outcome, done.outputs.error.clone()))
                } else {
                    None
                }
            } else {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("barrier state {:?} has no decider", act.state.name),
                );
                Some((act.state.id.clone(), OutcomeId::ABORTED, None))
            }
        } else {
            order.first().and_then(|&i| {
                let done = finished[i].as_ref()?;
                let ch = &children[i];
                // The finisher's values are merged once more, so that they are the newest.
                self.merge_outputs(
                    &idx,
                    Some(ch.pos),
                    &ch.state,
                    &done.outputs,
                    &mut scoped,
                    delta.as_mut(),
                    &ch.act.path,
                );
                Some((ch.state.id.clone(), done.outcome, done.outputs.error.clone()))
            })
        };

        let final_outcome = match decided {
            None => OutcomeId::PREEMPTED,
            Some((who, oc, error)) => loop {
                self.refresh(act, &mut idx, &mut seen);
                match idx.transition(&who, oc) {
                    Some(Target::Outcome(o)) => {
                        if let Some(e) = error {
                            put_error(&act.state.output_data_ports, &mut outputs, e);
                        }
                        break *o;
                    }
                    _ if oc.is_reserved() || act.preempted() => {
                        put_error(&act.state.output_data_ports, &mut outputs, self.host_error("state aborted"));
                        break if oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED };
                    }
                    _ => {
                        self.log(
                            Some(&act.path),
                            LogLevel::WARNING,
                            format!("state {:?} waits for a transition from outcome {oc} of {who:?}", act.state.name),
                        );
                        if act.wait_for_change(self.config.wait_recheck) {
                            break OutcomeId::PREEMPTED;
                        }
                    }
                }
            },
        };
        self.container_outputs(&idx, &scoped, &mut outputs, &act.path);
        let final_outcome = if act.preempted() { OutcomeId::PREEMPTED } else { final_outcome };
        let outputs_arc = Arc::new(outputs);
        let r = self.return_record(
            br,
            act,
            CallType::Container,
            outputs_arc.clone(),
            outcome_of(&act.state, final_outcome),
            act.id,
            delta.unwrap_or_default(),
        );
        self.record(br, r);
        Some((final_outcome, Arc::try_unwrap(outputs_arc).unwrap_or_else(|a| (*a).clone())))
    }
}

/// A child of a concurrency state, as its end sees it.
struct BranchChild {
    state: Arc<State>,
    pos: u32,
    act: Arc<Activation>,
    first: Option<RecordId>,
}

/// What one branch thread does (a forward run, or a backward step into it), given its history position.
struct BranchJob {
    act: Arc<Activation>,
    first: Option<RecordId>,
    run: Box<dyn FnOnce(&mut Branch) -> Finished + Send>,
}

/// A branch's result and the last history record it wrote.
type BranchDone = (Finished, Option<RecordId>);

/// Where the branches of a concurrency state report, and where the container takes their results from:
/// in the order they finished (barrier) or in child order (preemptive), as RAFCON joins them. The container
/// is woken only when what it waits for has come (not once per branch: with a hundred branches those
/// wake-ups alone took longer than the whole preemption).
struct Collector {
    state: Mutex<Reports>,
    cond: Condvar,
    /// Take results in the order they came, else in child order.
    arrival: bool,
    /// The concurrency state: told whether it goes on (it is at rest only while it waits for a branch that
    /// has not finished).
    owner: Arc<Activation>,
}

struct Reports {
    slots: Vec<Option<BranchDone>>,
    /// Child indices in the order they reported.
    order: Vec<usize>,
    /// How many results the container has taken.
    taken: usize,
    /// The container waits for this many reports (`wait_count`) or for its next result (`take`).
    want: Option<Want>,
}

#[derive(Clone, Copy)]
enum Want {
    Count(usize),
    Next,
}

impl Reports {
    /// The index of the next result the container takes, if it is there.
    fn ready(&self, arrival: bool) -> Option<usize> {
        let k = self.taken;
        if arrival { self.order.get(k).copied() } else { self.slots.get(k).and_then(|s| s.as_ref()).map(|_| k) }
    }
}

impl Collector {
    fn new(n: usize, arrival: bool, owner: Arc<Activation>) -> Collector {
        let reports =
            Reports { slots: (0..n).map(|_| None).collect(), order: Vec::with_capacity(n), taken: 0, want: None };
        owner.set_busy(true);
        Collector { state: Mutex::new(reports), cond: Condvar::new(), arrival, owner }
    }

    /// Branch `i` reports (`branch`: its activation, then marked as reported).
    fn put(&self, i: usize, done: Finished, last: Option<RecordId>, branch: Option<&Activation>) {
        let wake = {
            let mut st = lock(&self.state);
            if i >= st.slots.len() || st.order.contains(&i) {
                return;
            }
            st.slots[i] = Some((done, last));
            st.order.push(i);
            let ready = st.ready(self.arrival).is_some();
            let wake = match st.want {
                Some(Want::Count(k)) => st.order.len() >= k,
                Some(Want::Next) => ready,
                None => false,
            };
            if wake {
                // It goes on now (set before it wakes, so that it is never seen at rest in between).
                self.owner.set_busy(true);
            }
            if let Some(b) = branch {
                // (after the owner's flag: whoever sees the branch reported sees the owner busy)
                b.set_reported();
            }
            wake
        };
        if wake {
            self.cond.notify_all();
        }
    }

    /// Waits until `k` branches have reported.
    fn wait_count(&self, k: usize) {
        let mut st = lock(&self.state);
        let k = k.min(st.slots.len());
        while st.order.len() < k {
            st.want = Some(Want::Count(k));
            self.owner.set_busy(false);
            st = self.cond.wait(st).unwrap_or_else(PoisonError::into_inner);
        }
        st.want = None;
        self.owner.set_busy(true);
    }

    /// The next result: in the order the branches finished, or in child order. Every branch reports
    /// exactly once, so this returns once per child.
    fn take(&self) -> (usize, BranchDone) {
        let mut st = lock(&self.state);
        let i = loop {
            if st.taken >= st.slots.len() {
                // More takes than children: nothing to give (not reached).
                return (0, (Finished::new(OutcomeId::ABORTED, Arc::default()), None));
            }
            if let Some(i) = st.ready(self.arrival) {
                break i;
            }
            st.want = Some(Want::Next);
            self.owner.set_busy(false);
            st = self.cond.wait(st).unwrap_or_else(PoisonError::into_inner);
        };
        st.want = None;
        st.taken += 1;
        self.owner.set_busy(true);
        let done = st.slots[i].take().unwrap_or_else(|| (Finished::new(OutcomeId::ABORTED, Arc::default()), None));
        (i, done)
    }

    /// The order the branches reported in.
    fn order(&self) -> Vec<usize> {
        lock(&self.state).order.clone()
    }
}

/// A branch's duty to report: if its job is dropped without running, it reports an abort.
struct Slot {
    collector: Arc<Collector>,
    index: usize,
    /// The branch's activation.
    act: Arc<Activation>,
    first: Option<RecordId>,
    done: bool,
}

impl Slot {
    fn put(&mut self, done: Finished, last: Option<RecordId>) {
        self.done = true;
        self.collector.put(self.index, done, last, Some(&self.act));
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        if !self.done {
            let aborted = Finished::new(OutcomeId::ABORTED, Arc::new(PortValues::new()));
            self.collector.put(self.index, aborted, self.first, Some(&self.act));
        }
    }
}

/// Roughly how many entries a container run's scoped data gets: its scoped variables and inputs, and the
/// outputs of each child.
fn scoped_capacity(state: &State) -> usize {
    let own = state.input_data_ports.len() + state.scoped_variables().map_or(0, |v| v.len());
    own + state.children().map(|c| c.output_data_ports.len()).sum::<usize>()
}

fn short_repr(v: &Value) -> String {
    let r = v.repr();
    if r.chars().count() > 80 { format!("{}…", r.chars().take(80).collect::<String>()) } else { r }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}
