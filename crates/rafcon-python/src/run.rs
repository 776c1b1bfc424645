//! Runs of a held machine from Python (`rafcon_rs._native.start`, `Execution`): the engine of a [`Doc`], made at
//! its first run, controlled as the debugger controls it, its events and history as Python values. What the
//! runs leave on the states is view.rs.

use crate::convert::to_py;
use crate::doc::Doc;
use crate::errors::value_error;
use crate::scoped::OrderedScoped;
use crate::state::scoped_data_dict;
use crate::view::{RunView, update_forward_level};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rafcon_engine::{CallType, ControlError, EngineConfig, Event, Record, RecordKind, RunId, StartMode, StartOptions};
use rafcon_engine::{Engine, EventKind};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{State, StatePath, Value};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

fn control_error(e: ControlError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

fn path_of(p: &str) -> PyResult<StatePath> {
    StatePath::parse(p).ok_or_else(|| value_error(format!("{p:?} is no state path (state ids joined by '/')")))
}

/// The engine of `doc`, made at its first run and given the machine as it is now at every run after.
fn engine_of(py: Python<'_>, doc: &Py<Doc>, config: EngineConfig) -> PyResult<Arc<RunView>> {
    let (sm, mut folders, loader, existing) = {
        let d = doc.get().lock();
        (d.sm.clone(), d.folders.clone(), d.loader.clone(), d.run.clone())
    };
    // A machine never saved still gets folder names: breakpoints are keyed by them.
    if folders.is_empty() {
        folders = rafcon_format::folders_of(&sm, std::path::Path::new(""), rafcon_format::SaveOptions::default());
    }
    if let Some(view) = existing {
        let same = view.engine.config().in_memory_history == config.in_memory_history
            && view.engine.config().recompile_scripts == config.recompile_scripts;
        if same && !view.engine.mode().is_running() {
            *view.engine.model().write().unwrap_or_else(PoisonError::into_inner) = sm;
            view.engine.set_state_folders(folders);
            view.engine.notify_model_changed();
            let e = view.engine.clone();
            py.detach(move || e.prepare_scripts());
            return Ok(view);
        }
    }
    let host = crate::host::PythonHost::shared_after(crate::init::ready)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let engine = Engine::new(sm, host, crate::proxy::shared_gvm(), config);
    engine.set_state_folders(folders);
    let loader = loader.unwrap_or_else(crate::libraries::current_loader);
    engine.set_library_resolver(Arc::new(move |p: &str, n: &str| {
        loader.library_content(p, n).map_err(|e| e.to_string().into())
    }));
    let engine = Arc::new(engine);
    let e = engine.clone();
    py.detach(move || e.prepare_scripts());
    let view = RunView::watch(engine);
    doc.get().lock().run = Some(view.clone());
    Ok(view)
}

/// A run of a held machine, controlled like the debugger controls it (`rafcon_rs.Execution` wraps it).
#[pyclass(module = "rafcon_rs._native", name = "Execution", frozen)]
pub struct Execution {
    view: Arc<RunView>,
    run: Mutex<Option<RunId>>,
    /// Runs the view had seen end when this one started.
    finished_before: u64,
    events: Mutex<Option<Receiver<Arc<Event>>>>,
    /// Started with events: after the last one, `next_event` says `None`.
    with_events: bool,
    /// This run's in-memory history (the engine's next run has its own): read only when asked for.
    history: Option<Arc<rafcon_engine::History>>,
}

/// Starts a run of `doc`: `mode` "run", "step" (hold before the first state), "run_to" (hold before
/// `path`), "run_selected" / "run_only" (`path`); `start_from` a path of state ids; `inputs` for the root;
/// `events`: keep every event for `next_event`. `in_memory_history` and `recompile_scripts` are RAFCON's
/// config flags; `breakpoints` (paths) replace the machine's breakpoints.
#[pyfunction]
#[pyo3(signature = (doc, inputs = Vec::new(), mode = "run", path = None, start_from = None, events = false,
                    in_memory_history = true, recompile_scripts = true, preemption_grace = 2.0, breakpoints = None))]
#[allow(clippy::too_many_arguments)]
pub fn start(
    py: Python<'_>,
    doc: Py<Doc>,
    inputs: Vec<(String, Bound<'_, PyAny>)>,
    mode: &str,
    path: Option<&str>,
    start_from: Option<&str>,
    events: bool,
    in_memory_history: bool,
    recompile_scripts: bool,
    preemption_grace: f64,
    breakpoints: Option<Vec<String>>,
) -> PyResult<Execution> {
    let config = EngineConfig {
        in_memory_history,
        recompile_scripts,
        escalation_grace: Duration::from_secs_f64(preemption_grace.clamp(0.0, 86_400.0)),
        ..EngineConfig::default()
    };
    let view = engine_of(py, &doc, config)?;
    update_forward_level(py);
    if let Some(paths) = breakpoints {
        view.engine.clear_breakpoints();
        for p in paths {
            view.engine.add_breakpoint(&path_of(&p)?).map_err(control_error)?;
        }
    }
    let mode = match mode {
        "run" => StartMode::Run,
        "step" => StartMode::Step,
        "run_to" => StartMode::RunTo(path_of(path.unwrap_or_default())?),
        "run_selected" | "run_only" => {
            StartMode::RunSelected { path: path_of(path.unwrap_or_default())?, only: mode == "run_only" }
        }
        other => return Err(value_error(format!("unknown start mode {other:?}"))),
    };
    let opts = StartOptions {
        start_from: start_from.map(path_of).transpose()?,
        inputs: inputs.iter().map(|(k, v)| (k.clone(), crate::convert::from_py(v))).collect(),
        replay: None,
        mode,
    };
    let receiver = events.then(|| view.engine.subscribe_lossless());
    let finished_before = view.info().finished_runs;
    let engine = view.engine.clone();
    let run = py.detach(move || engine.start(opts)).map_err(control_error)?;
    let with_events = receiver.is_some();
    let history = view.engine.history();
    Ok(Execution {
        view,
        run: Mutex::new(Some(run)),
        finished_before,
        events: Mutex::new(receiver),
        with_events,
        history,
    })
}

fn outcome_tuple(o: &rafcon_model::Outcome) -> (i64, String) {
    (o.id.0, o.name.clone())
}

/// A run's result as a dict: `outcome` (id, name), `outputs`, `states_executed`, `exec_s`.
fn result_dict<'py>(py: Python<'py>, r: &rafcon_engine::RunResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("outcome", outcome_tuple(&r.outcome))?;
    let outputs = PyDict::new(py);
    for (k, v) in &r.outputs {
        outputs.set_item(k, to_py(py, v, false)?)?;
    }
    d.set_item("outputs", outputs)?;
    d.set_item("states_executed", r.states_executed)?;
    d.set_item("exec_s", r.exec_time.as_secs_f64())?;
    Ok(d)
}

fn values<'py>(py: Python<'py>, named: Vec<(String, Value)>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in named {
        d.set_item(k, to_py(py, &v, false)?)?;
    }
    Ok(d)
}

/// An engine event as a dict (`type`, `seq`, `time` and what the event carries).
fn event_dict<'py>(py: Python<'py>, e: &Event) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("seq", e.seq)?;
    d.set_item("time", e.time)?;
    let p = |p: &StatePath| p.to_string();
    match &e.kind {
        EventKind::ModeChanged { mode } => {
            d.set_item("type", "mode")?;
            d.set_item("mode", mode.name())?;
        }
        EventKind::RunStarted { root, start_from } => {
            d.set_item("type", "run_started")?;
            d.set_item("path", p(root))?;
            d.set_item("start_from", start_from.as_ref().map(p))?;
        }
        EventKind::RunFinished { outcome, states_executed, exec_s } => {
            d.set_item("type", "run_finished")?;
            d.set_item("outcome", outcome_tuple(outcome))?;
            d.set_item("states_executed", states_executed)?;
            d.set_item("exec_s", exec_s)?;
        }
        EventKind::StateEntered { path, state, inputs, activation } => {
            d.set_item("type", "entered")?;
            d.set_item("path", p(path))?;
            d.set_item("name", &state.name)?;
            d.set_item("state_type", state.state_type().class_name())?;
            d.set_item("run_id", activation)?;
            d.set_item("inputs", values(py, inputs.named_inputs(state))?)?;
        }
        EventKind::StateLeft { path, state, outcome, outputs, activation } => {
            d.set_item("type", "left")?;
            d.set_item("path", p(path))?;
            d.set_item("name", &state.name)?;
            d.set_item("state_type", state.state_type().class_name())?;
            d.set_item("run_id", activation)?;
            d.set_item("outcome", outcome_tuple(outcome))?;
            d.set_item("outputs", values(py, outputs.named_outputs(state))?)?;
        }
        EventKind::StatusChanged { path, status } => {
            d.set_item("type", "status")?;
            d.set_item("path", p(path))?;
            d.set_item("status", status.name())?;
        }
        EventKind::Log { path, level, logger, message } => {
            d.set_item("type", "log")?;
            d.set_item("path", path.as_ref().map(|x| p(x)))?;
            d.set_item("level", level.0)?;
            d.set_item("logger", logger)?;
            d.set_item("message", message)?;
        }
        EventKind::Escalated { path, after_s, attempt } => {
            d.set_item("type", "escalated")?;
            d.set_item("path", p(path))?;
            d.set_item("after_s", after_s)?;
            d.set_item("attempt", attempt)?;
        }
        EventKind::Held { path, breakpoint, .. } => {
            d.set_item("type", "held")?;
            d.set_item("path", p(path))?;
            d.set_item("breakpoint", breakpoint)?;
        }
        EventKind::SteppedBack { path, state } => {
            d.set_item("type", "stepped_back")?;
            d.set_item("path", p(path))?;
            d.set_item("name", &state.name)?;
        }
    }
    Ok(d)
}

/// One history record as a tuple for python/rafcon_rs/_history.py: (record number, item type, call type, path, state type,
/// run id of the activation, timestamp, (data by port name, the scoped data of the container the record is
/// about — RAFCON's `state_for_scoped_data` — or None), outcome (id, name) or None, index of the previous
/// record or None, concurrency branches [(child id, index of its first record)], whether it was taken back).
type RecordTuple<'py> = (
    u32,
    &'static str,
    &'static str,
    String,
    &'static str,
    u64,
    f64,
    (Bound<'py, PyDict>, Option<Bound<'py, PyDict>>),
    Option<(i64, String)>,
    Option<u32>,
    Vec<(String, u32)>,
    bool,
);

/// The scoped data each record's item carries, replayed from the records' writes (RAFCON copies the table
/// into every call and return item).
#[derive(Default)]
struct ScopedReplay {
    /// Per container run (its activation): the container as it ran, its table.
    runs: FxHashMap<u64, (Arc<State>, OrderedScoped)>,
}

impl ScopedReplay {
    /// Applies `r`'s writes and returns the table its item shows: a container's own records show its table,
    /// a child's the table of the container it runs in; the start record and a root execution state none.
    fn take<'py>(&mut self, py: Python<'py>, r: &Record) -> PyResult<Option<Bound<'py, PyDict>>> {
        if r.scope == 0 || r.undone {
            return Ok(None);
        }
        if r.scope == r.activation {
            self.runs.entry(r.scope).or_insert_with(|| (r.state.clone(), OrderedScoped::default()));
        }
        let Some((container, table)) = self.runs.get_mut(&r.scope) else { return Ok(None) };
        // RAFCON compat: a concurrency state writes a child's return item before the child's outputs
        // reach its scoped data.
        let before =
            matches!(r.kind, RecordKind::Return(CallType::Execute, _)) && container.state_type().is_concurrency();
        let shown = if before { Some(scoped_data_dict(py, container, table)?) } else { None };
        table.apply(container, matches!(r.kind, RecordKind::Call(CallType::Container)), &r.changes);
        match (shown, &r.kind) {
            (_, RecordKind::Concurrency(_) | RecordKind::Start) => Ok(None),
            (Some(d), _) => Ok(Some(d)),
            (None, _) => scoped_data_dict(py, container, table).map(Some),
        }
    }
}

fn record_tuple<'py>(py: Python<'py>, r: &Record, scoped: Option<Bound<'py, PyDict>>) -> PyResult<RecordTuple<'py>> {
    let (item, call) = match &r.kind {
        RecordKind::Start => ("StateMachineStartItem", "EXECUTE"),
        RecordKind::Call(c) => ("CallItem", c.name()),
        RecordKind::Return(c, _) => ("ReturnItem", c.name()),
        RecordKind::Concurrency(_) => ("ConcurrencyItem", "CONTAINER"),
    };
    let data = match &r.kind {
        RecordKind::Call(_) => values(py, r.data.named_inputs(&r.state))?,
        RecordKind::Return(..) => values(py, r.data.named_outputs(&r.state))?,
        _ => PyDict::new(py),
    };
    let branches = match &r.kind {
        RecordKind::Concurrency(b) => b.iter().map(|(id, first)| (id.as_str().to_string(), first.0)).collect(),
        _ => Vec::new(),
    };
    Ok((
        r.id.0,
        item,
        call,
        r.path.to_string(),
        r.state.state_type().class_name(),
        r.activation,
        r.time,
        (data, scoped),
        r.outcome().map(|o| outcome_tuple(&o)),
        r.prev.map(|p| p.0),
        branches,
        r.undone,
    ))
}

#[pymethods]
impl Execution {
    fn pause(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.pause()).map_err(control_error)
    }

    fn resume(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.resume()).map_err(control_error)
    }

    fn step_mode(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.step_mode()).map(|_| ()).map_err(control_error)
    }

    fn step_into(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.step_into()).map(|_| ()).map_err(control_error)
    }

    fn step_over(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.step_over()).map(|_| ()).map_err(control_error)
    }

    fn step_out(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.step_out()).map(|_| ()).map_err(control_error)
    }

    fn step_back(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        py.detach(move || e.step_back()).map_err(control_error)
    }

    fn run_to(&self, py: Python<'_>, path: &str) -> PyResult<()> {
        let p = path_of(path)?;
        let e = self.view.engine.clone();
        py.detach(move || e.run_to(p)).map(|_| ()).map_err(control_error)
    }

    // Every engine call below runs without the interpreter lock: the engine's threads take its locks and then
    // the interpreter lock (scripts, value copies), so holding the interpreter lock while waiting for an
    // engine lock deadlocks.

    fn add_breakpoint(&self, py: Python<'_>, path: &str) -> PyResult<String> {
        let (p, e) = (path_of(path)?, self.view.engine.clone());
        py.detach(move || e.add_breakpoint(&p)).map(|b| b.key).map_err(control_error)
    }

    fn remove_breakpoint(&self, py: Python<'_>, path: &str) -> PyResult<()> {
        let (p, e) = (path_of(path)?, self.view.engine.clone());
        py.detach(move || e.remove_breakpoint(&p)).map_err(control_error)
    }

    fn enable_breakpoint(&self, py: Python<'_>, path: &str, enabled: bool) -> PyResult<()> {
        let (p, e) = (path_of(path)?, self.view.engine.clone());
        py.detach(move || e.enable_breakpoint(&p, enabled)).map_err(control_error)
    }

    /// (key, state name, enabled) of every breakpoint.
    fn breakpoints(&self, py: Python<'_>) -> Vec<(String, String, bool)> {
        let e = self.view.engine.clone();
        py.detach(move || e.breakpoints().into_iter().map(|b| (b.key, b.name, b.enabled)).collect())
    }

    /// Stops the run (preemption handlers run); `Ok` also when it has ended already.
    fn stop(&self, py: Python<'_>) -> PyResult<()> {
        let e = self.view.engine.clone();
        match py.detach(move || e.stop()) {
            Ok(()) | Err(ControlError::NotRunning) => Ok(()),
            Err(e) => Err(control_error(e)),
        }
    }

    /// Waits for the run's end (at most `timeout` seconds) and returns its result dict, `None` on timeout.
    /// Ctrl-C meanwhile stops the machine and raises `KeyboardInterrupt`.
    #[pyo3(signature = (timeout = None))]
    fn join<'py>(&self, py: Python<'py>, timeout: Option<f64>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let deadline = timeout.map(|t| Instant::now() + Duration::from_secs_f64(t.clamp(0.0, 1e9)));
        loop {
            let slice = Duration::from_millis(50);
            let wait = match deadline {
                Some(d) => d.saturating_duration_since(Instant::now()).min(slice),
                None => slice,
            };
            let e = self.view.engine.clone();
            let result = py.detach(move || e.join(Some(wait)));
            if let Some(r) = result {
                let runs = self.finished_before + 1;
                let v = self.view.clone();
                py.detach(move || v.wait_runs(runs, Duration::from_secs(5)));
                return Ok(Some(result_dict(py, &r)?));
            }
            if let Err(interrupted) = py.check_signals() {
                let e = self.view.engine.clone();
                py.detach(move || {
                    let _ = e.stop();
                    e.join(Some(Duration::from_secs(10)))
                });
                return Err(interrupted);
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(None);
            }
        }
    }

    /// The engine's mode (`STARTED`, `PAUSED`, `STEP_MODE`, `STOPPED`, `FINISHED`, …).
    #[getter]
    fn mode(&self, py: Python<'_>) -> &'static str {
        let e = self.view.engine.clone();
        py.detach(move || e.mode().name())
    }

    /// Whether the run has ended.
    #[getter]
    fn finished(&self, py: Python<'_>) -> bool {
        let e = self.view.engine.clone();
        py.detach(move || !e.mode().is_running())
    }

    /// The paths where execution holds now (before which state), with whether it is a breakpoint.
    fn holds(&self, py: Python<'_>) -> Vec<(String, bool)> {
        let e = self.view.engine.clone();
        py.detach(move || e.holds().into_iter().map(|h| (h.before.to_string(), h.breakpoint)).collect())
    }

    /// Waits until execution holds somewhere or the run ends (at most `timeout` seconds): whether it holds.
    #[pyo3(signature = (timeout = None))]
    fn wait_for_hold(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let deadline = timeout.map(|t| Instant::now() + Duration::from_secs_f64(t.clamp(0.0, 1e9)));
        loop {
            let e = self.view.engine.clone();
            let (holds, running) = py.detach(move || (!e.holds().is_empty(), e.mode().is_running()));
            if holds {
                return Ok(true);
            }
            if !running {
                return Ok(false);
            }
            py.check_signals()?;
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(false);
            }
            py.detach(|| std::thread::sleep(Duration::from_millis(2)));
        }
    }

    /// The next event (a dict), waiting at most `timeout` seconds (`None`: until the run's events end);
    /// `None` once the run has ended and its events are read, or on timeout.
    #[pyo3(signature = (timeout = None))]
    fn next_event<'py>(&self, py: Python<'py>, timeout: Option<f64>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let deadline = timeout.map(|t| Instant::now() + Duration::from_secs_f64(t.clamp(0.0, 1e9)));
        loop {
            // The receiver is taken out while waiting (a receiver cannot be shared between threads).
            let Some(rx) = self.events.lock().unwrap_or_else(PoisonError::into_inner).take() else {
                if self.with_events {
                    return Ok(None);
                }
                return Err(PyRuntimeError::new_err("this run was started without events=True"));
            };
            let slice = Duration::from_millis(50);
            let wait = match deadline {
                Some(d) => d.saturating_duration_since(Instant::now()).min(slice),
                None => slice,
            };
            let (rx, got) = py.detach(move || {
                let got = rx.recv_timeout(wait);
                (rx, got)
            });
            *self.events.lock().unwrap_or_else(PoisonError::into_inner) = Some(rx);
            match got {
                Ok(e) => {
                    if matches!(e.kind, EventKind::RunFinished { .. }) {
                        *self.events.lock().unwrap_or_else(PoisonError::into_inner) = None;
                    }
                    return Ok(Some(event_dict(py, &e)?));
                }
                Err(RecvTimeoutError::Disconnected) => return Ok(None),
                Err(RecvTimeoutError::Timeout) => {
                    py.check_signals()?;
                    if deadline.is_some_and(|d| Instant::now() >= d) {
                        return Ok(None);
                    }
                }
            }
        }
    }

    /// Whether events are still to come (`next_event` returns `None` after the run's last one).
    #[getter]
    fn has_events(&self) -> bool {
        self.events.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }

    /// The in-memory execution history of the run as record tuples (see `RecordTuple`).
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        let e = self.view.engine.clone();
        let own = self.history.clone();
        let records = py.detach(move || own.or_else(|| e.history()).map(|h| h.records()));
        if let Some(records) = records {
            let mut scoped = ScopedReplay::default();
            for r in records {
                let table = scoped.take(py, &r)?;
                out.append(record_tuple(py, &r, table)?)?;
            }
        }
        Ok(out)
    }

    /// Every running state: (path, name, state type, status).
    fn active_states(&self, py: Python<'_>) -> Vec<(String, String, &'static str, &'static str)> {
        let e = self.view.engine.clone();
        py.detach(move || {
            e.active_states()
                .into_iter()
                .map(|a| (a.path.to_string(), a.name, a.state_type.class_name(), a.status.name()))
                .collect()
        })
    }

    /// The run's number within its machine's engine.
    #[getter]
    fn run_number(&self) -> Option<u64> {
        self.run.lock().unwrap_or_else(PoisonError::into_inner).map(|r| r.0)
    }
}
