//! The Python objects a script sees: `self` (spec 4.4), `gvm` (spec 4.5), outcome objects, and the
//! `sys.stdout`/`sys.stderr` replacement that turns `print` into log lines of the running state.

use crate::convert::{deepcopy, from_py, resolve_type, to_py, type_name};
use pyo3::exceptions::{PyAttributeError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyType};
use rafcon_engine::{GlobalVariableManager, GvmError, LogLevel, ScriptContext, SetOptions};
use rafcon_model::{
    DataPort, DataPortId, DataType, Edit, IdMap, Outcome, OutcomeId, State, StateId, StateKind, StatePath, StateType,
    Value,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

thread_local! {
    /// The state whose script runs on this thread (a stack, in case a host is re-entered).
    static CURRENT: RefCell<Vec<ScriptContext>> = const { RefCell::new(Vec::new()) };
    /// Partial lines printed on this thread: stdout, stderr.
    static PRINTED: RefCell<[String; 2]> = const { RefCell::new([String::new(), String::new()]) };
}

/// Marks `ctx` as the state running on this thread until the guard is dropped.
pub struct CurrentGuard;

pub fn enter(ctx: &ScriptContext) -> CurrentGuard {
    CURRENT.with(|c| c.borrow_mut().push(ctx.clone()));
    CurrentGuard
}

impl Drop for CurrentGuard {
    fn drop(&mut self) {
        flush_printed();
        CURRENT.with(|c| {
            c.borrow_mut().pop();
        });
    }
}

fn with_current<R>(f: impl FnOnce(Option<&ScriptContext>) -> R) -> R {
    CURRENT.with(|c| f(c.borrow().last()))
}

/// A log line from Python code: to the running state's log, or to stderr when no state runs on this
/// thread (a thread the script started itself).
fn log_line(level: LogLevel, logger: Option<&str>, message: &str) {
    with_current(|ctx| match ctx {
        Some(ctx) => {
            match logger {
                Some(l) => ctx.log_as(l, level, message),
                None => ctx.log(level, message),
            }
            // A flood of output is slowed down to what its readers take, not dropped.
            crate::interrupt::pace_output(ctx);
        }
        // `eprintln!` would panic on a closed stderr; a line nobody can read is dropped.
        None => {
            use std::io::Write;
            let _ =
                writeln!(std::io::stderr().lock(), "{:>8} - {}:  {message}", level.name(), logger.unwrap_or("python"));
        }
    });
}

#[pyfunction]
pub fn emit_log(level: i64, name: &str, message: &str) {
    log_line(LogLevel(level.clamp(0, 255) as u8), Some(name), message);
}

fn flush_printed() {
    let pending: Vec<(usize, String)> = PRINTED.with(|p| {
        let mut p = p.borrow_mut();
        let mut out = Vec::new();
        for (i, buf) in p.iter_mut().enumerate() {
            if !buf.is_empty() {
                out.push((i, std::mem::take(buf)));
            }
        }
        out
    });
    for (i, text) in pending {
        log_line(if i == 0 { LogLevel::INFO } else { LogLevel::WARNING }, None, &text);
    }
}

/// `sys.stdout` / `sys.stderr`: complete lines become log lines (INFO / WARNING) of the state printing
/// them; the rest waits for its newline or the end of the script.
#[pyclass(module = "_rafcon_rs")]
pub struct OutStream {
    err: bool,
}

#[pymethods]
impl OutStream {
    #[new]
    fn new(err: bool) -> OutStream {
        OutStream { err }
    }

    fn write(&self, text: &str) -> usize {
        let i = self.err as usize;
        let lines: Vec<String> = PRINTED.with(|p| {
            let mut p = p.borrow_mut();
            p[i].push_str(text);
            let mut out = Vec::new();
            while let Some(pos) = p[i].find('\n') {
                let line: String = p[i].drain(..=pos).collect();
                out.push(line.trim_end_matches(['\n', '\r']).to_string());
            }
            out
        });
        for l in lines {
            log_line(if self.err { LogLevel::WARNING } else { LogLevel::INFO }, None, &l);
        }
        text.chars().count()
    }

    fn flush(&self) {}

    fn isatty(&self) -> bool {
        false
    }

    fn writable(&self) -> bool {
        true
    }

    fn readable(&self) -> bool {
        false
    }

    #[getter]
    fn encoding(&self) -> &'static str {
        "utf-8"
    }

    #[getter]
    fn errors(&self) -> &'static str {
        "strict"
    }
}

/// The global variable manager every script of this process shares (also offered to engines).
pub fn shared_gvm() -> Arc<GlobalVariableManager> {
    static GVM: OnceLock<Arc<GlobalVariableManager>> = OnceLock::new();
    GVM.get_or_init(|| Arc::new(GlobalVariableManager::new())).clone()
}

/// `rafcon.core.singleton.global_variable_manager` of the shim.
#[pyfunction]
pub fn process_gvm() -> GvmProxy {
    GvmProxy { gvm: shared_gvm() }
}

/// The shim's `rafcon.core.singleton.state_machine_execution_engine.stop()`: stops the machine of the
/// state running on this thread.
#[pyfunction]
pub fn stop_current_machine() -> bool {
    with_current(|ctx| match ctx {
        Some(ctx) => {
            ctx.stop_machine();
            true
        }
        None => false,
    })
}

/// `_rafcon_rs.ask_dialog(title, text, options, entry=None, checkboxes=())`, for the generic dialog
/// libraries: asks the operator (terminal or GUI) and waits without the GIL. Returns `None` if the state
/// was preempted, else `{"option": index or None (closed), "text": str or None, "checked": [bool]}`.
#[pyfunction]
#[pyo3(signature = (title, text, options, entry = None, checkboxes = Vec::new()))]
pub fn ask_dialog<'py>(
    py: Python<'py>,
    title: String,
    text: String,
    options: Vec<String>,
    entry: Option<String>,
    checkboxes: Vec<String>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some(ctx) = with_current(|c| c.cloned()) else {
        return Err(PyRuntimeError::new_err("ask_dialog: no state runs on this thread"));
    };
    let request = rafcon_engine::DialogRequest {
        id: 0,
        state_path: String::new(),
        state_name: String::new(),
        title,
        text,
        options,
        entry,
        checkboxes,
    };
    let Some(answer) = py.detach(move || ctx.ask(request)) else { return Ok(None) };
    let d = PyDict::new(py);
    d.set_item("option", answer.option)?;
    d.set_item("text", answer.text)?;
    d.set_item("checked", answer.checked)?;
    Ok(Some(d))
}

/// An outcome object (`.outcome_id`, `.name`), as the decider queries return them.
#[pyclass(name = "Outcome", module = "rafcon_rs", frozen, eq, hash)]
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct OutcomeProxy {
    #[pyo3(get)]
    outcome_id: i64,
    #[pyo3(get)]
    name: String,
}

#[pymethods]
impl OutcomeProxy {
    fn __repr__(&self) -> String {
        format!("Outcome(outcome_id={}, name={:?})", self.outcome_id, self.name)
    }
}

impl From<&Outcome> for OutcomeProxy {
    fn from(o: &Outcome) -> Self {
        OutcomeProxy { outcome_id: o.id.0, name: o.name.clone() }
    }
}

/// A data port as scripts see it in `self.input_data_ports` / `self.output_data_ports`.
#[pyclass(name = "DataPort", module = "rafcon_rs", frozen)]
pub struct PortProxy {
    #[pyo3(get)]
    data_port_id: i64,
    #[pyo3(get)]
    name: String,
    data_type: DataType,
    default: Value,
}

#[pymethods]
impl PortProxy {
    #[getter]
    fn data_type<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        resolve_type(py, &self.data_type).unwrap_or_else(|| PyString::new(py, self.data_type.name()).into_any())
    }

    #[getter]
    fn default_value<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.default, false)
    }

    fn __repr__(&self) -> String {
        format!("DataPort(data_port_id={}, name={:?}, data_type={})", self.data_port_id, self.name, self.data_type)
    }
}

/// A state other than the running one (`self.parent`, `get_previously_executed_state()`). A container
/// reached through `self.parent` can be changed by the script (spec 4.4): each change is an edit of the
/// running machine, applied as the engine applies live edits.
#[pyclass(name = "StateInfo", module = "rafcon_rs", frozen)]
pub struct StateInfo {
    state: Arc<State>,
    /// Where the state is in the machine (not known for `get_previously_executed_state()`).
    path: Option<StatePath>,
    /// The running script's context: for reading the machine as it is now and for edits.
    ctx: Option<ScriptContext>,
    /// The running state's parent: its preempted flag is live.
    is_parent: bool,
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(e.to_string())
}

impl StateInfo {
    /// The parent of the running state.
    pub fn parent_of(ctx: &ScriptContext) -> Option<StateInfo> {
        let state = ctx.parent_state()?.clone();
        let path = ctx.parent_path().map(|p| (**p).clone());
        Some(StateInfo { state, path, ctx: Some(ctx.clone()), is_parent: true })
    }

    /// A state known only by its object (no path).
    pub fn detached(state: Arc<State>) -> StateInfo {
        StateInfo { state, path: None, ctx: None, is_parent: false }
    }

    fn at(&self, path: StatePath) -> Option<StateInfo> {
        let ctx = self.ctx.as_ref()?;
        let state = ctx.state_at(&path)?;
        Some(StateInfo { state, path: Some(path), ctx: Some(ctx.clone()), is_parent: false })
    }

    /// Applies an edit to the running machine (the interpreter lock released meanwhile).
    fn edit(&self, py: Python<'_>, make: impl FnOnce(&StatePath) -> Edit) -> PyResult<Edit> {
        let (Some(ctx), Some(path)) = (&self.ctx, &self.path) else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "state {:?} cannot be changed from a script (only containers reached through self.parent can)",
                self.state.name
            )));
        };
        let edit = make(path);
        let ctx = ctx.clone();
        let applied = py.detach(move || ctx.edit_machine(edit)).map_err(value_error)?;
        Ok(applied.edit)
    }

    /// The state a script described with the shim's `ExecutionState(...)`, `LibraryState(...)`, …
    fn new_state(&self, py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<State> {
        let kind: String = spec
            .getattr("_rafcon_rs_type")
            .and_then(|t| t.extract())
            .map_err(|_| value_error("add_state needs a state made with RAFCON's state classes"))?;
        let name: String = spec.getattr("name")?.extract()?;
        let id: String = spec.getattr("state_id")?.extract()?;
        let mut state = if kind == "LibraryState" {
            let lp: String = spec.getattr("library_path")?.extract()?;
            let ln: String = spec.getattr("library_name")?.extract()?;
            let ctx = self.ctx.clone().ok_or_else(|| value_error("no machine to add a library to"))?;
            let (lp2, ln2) = (lp.clone(), ln.clone());
            let (content, version) = py.detach(move || ctx.library(&lp2, &ln2)).map_err(value_error)?;
            let mut lib = rafcon_model::LibraryState::new(lp, ln);
            lib.version = version;
            rafcon_model::edit::library_state(name, lib, content)
        } else {
            let ty = StateType::parse(&kind).ok_or_else(|| value_error(format!("unknown state class {kind}")))?;
            let mut state = State::new(ty, name);
            let outcomes = spec.getattr("outcomes")?.cast_into::<PyDict>()?;
            state.outcomes = IdMap::new();
            for (k, v) in outcomes.iter() {
                let oid = OutcomeId(k.extract()?);
                state.outcomes.insert(oid, rafcon_model::Outcome { id: oid, name: v.extract()? });
            }
            for (attr, ports) in
                [("input_data_ports", &mut state.input_data_ports), ("output_data_ports", &mut state.output_data_ports)]
            {
                for (k, v) in spec.getattr(attr)?.cast_into::<PyDict>()?.iter() {
                    let (pname, ty, default): (String, String, Bound<'_, PyAny>) = v.extract()?;
                    let pid = DataPortId(k.extract()?);
                    let port = DataPort {
                        id: pid,
                        name: pname,
                        data_type: DataType::new(&ty),
                        default_value: from_py(&default),
                    };
                    ports.insert(pid, port);
                }
            }
            let script = spec.getattr("script_text")?;
            if !script.is_none()
                && let StateKind::Execution { script: s } = &mut state.kind
            {
                *s = Some(Arc::from(script.extract::<String>()?.as_str()));
            }
            state
        };
        state.id = StateId::new(id);
        Ok(state)
    }
}

#[pymethods]
impl StateInfo {
    #[getter]
    fn name(&self) -> &str {
        &self.state.name
    }

    #[getter]
    fn state_id(&self) -> &str {
        self.state.id.as_str()
    }

    #[getter]
    fn description(&self) -> Option<&str> {
        self.state.effective_description()
    }

    #[getter]
    fn preempted(&self) -> bool {
        self.is_parent && self.ctx.as_ref().is_some_and(|c| c.parent_preempted())
    }

    #[pyo3(signature = (by_name = false))]
    fn get_path(&self, by_name: bool) -> String {
        let _ = by_name;
        self.path.as_ref().map(|p| p.to_string()).unwrap_or_default()
    }

    /// The container around this state, as it is now.
    #[getter]
    fn parent(&self) -> Option<StateInfo> {
        self.at(self.path.as_ref()?.parent()?)
    }

    /// The children by id, as they are now (edits included).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let Some(path) = &self.path else { return Ok(d) };
        let current = self.ctx.as_ref().and_then(|c| c.state_at(path)).unwrap_or_else(|| self.state.clone());
        for child in current.children() {
            if let Some(info) = self.at(path.child(&child.id)) {
                d.set_item(child.id.as_str(), Py::new(py, info)?)?;
            }
        }
        Ok(d)
    }

    /// Adds a state made with RAFCON's classes (`ExecutionState`, `HierarchyState`, `LibraryState`, …);
    /// returns its id.
    #[pyo3(signature = (state, storage_load = false))]
    fn add_state(&self, py: Python<'_>, state: &Bound<'_, PyAny>, storage_load: bool) -> PyResult<String> {
        let _ = storage_load;
        let new = self.new_state(py, state)?;
        match self.edit(py, |p| Edit::AddState { parent: p.clone(), state: Box::new(new), index: None })? {
            Edit::AddState { state, .. } => Ok(state.id.as_str().to_string()),
            _ => Err(value_error("add_state: unexpected result")),
        }
    }

    #[pyo3(signature = (state_id, recursive = true, force = false, destroy = true))]
    fn remove_state(
        &self,
        py: Python<'_>,
        state_id: &str,
        recursive: bool,
        force: bool,
        destroy: bool,
    ) -> PyResult<()> {
        let _ = (recursive, force, destroy);
        self.edit(py, |p| Edit::RemoveState { path: p.child(&StateId::new(state_id)) }).map(|_| ())
    }

    /// Adds a transition; `from_state_id` and `from_outcome` None make it the start transition,
    /// `to_state_id` None (or this container's id) leads to this container's outcome `to_outcome`.
    #[pyo3(signature = (from_state_id, from_outcome, to_state_id, to_outcome, transition_id = None))]
    fn add_transition(
        &self,
        py: Python<'_>,
        from_state_id: Option<&str>,
        from_outcome: Option<i64>,
        to_state_id: Option<&str>,
        to_outcome: Option<i64>,
        transition_id: Option<i64>,
    ) -> PyResult<i64> {
        let own = self.state.id.clone();
        let edit = self.edit(py, |p| Edit::AddTransition {
            container: p.clone(),
            id: transition_id.map(rafcon_model::TransitionId),
            from_state: from_state_id.map(StateId::new),
            from_outcome: from_outcome.map(OutcomeId),
            to_state: to_state_id.map_or(own, StateId::new),
            to_outcome: to_outcome.map(OutcomeId),
        })?;
        match edit {
            Edit::AddTransition { id: Some(id), .. } => Ok(id.0),
            _ => Err(value_error("add_transition: no id was assigned")),
        }
    }

    #[pyo3(signature = (transition_id, destroy = true))]
    fn remove_transition(&self, py: Python<'_>, transition_id: i64, destroy: bool) -> PyResult<()> {
        let _ = destroy;
        let id = rafcon_model::TransitionId(transition_id);
        self.edit(py, |p| Edit::RemoveTransition { container: p.clone(), id }).map(|_| ())
    }

    #[pyo3(signature = (from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id = None))]
    fn add_data_flow(
        &self,
        py: Python<'_>,
        from_state_id: &str,
        from_data_port_id: i64,
        to_state_id: &str,
        to_data_port_id: i64,
        data_flow_id: Option<i64>,
    ) -> PyResult<i64> {
        let edit = self.edit(py, |p| Edit::AddDataFlow {
            container: p.clone(),
            id: data_flow_id.map(rafcon_model::DataFlowId),
            from_state: StateId::new(from_state_id),
            from_key: DataPortId(from_data_port_id),
            to_state: StateId::new(to_state_id),
            to_key: DataPortId(to_data_port_id),
        })?;
        match edit {
            Edit::AddDataFlow { id: Some(id), .. } => Ok(id.0),
            _ => Err(value_error("add_data_flow: no id was assigned")),
        }
    }

    #[pyo3(signature = (data_flow_id, destroy = true))]
    fn remove_data_flow(&self, py: Python<'_>, data_flow_id: i64, destroy: bool) -> PyResult<()> {
        let _ = destroy;
        let id = rafcon_model::DataFlowId(data_flow_id);
        self.edit(py, |p| Edit::RemoveDataFlow { container: p.clone(), id }).map(|_| ())
    }

    fn __repr__(&self) -> String {
        format!("{} {:?} [{}]", self.state.state_type().class_name(), self.state.name, self.state.id)
    }
}

fn secs(t: Option<f64>) -> Option<Duration> {
    t.map(|t| Duration::from_secs_f64(if t.is_finite() { t.max(0.0) } else { 1e9 }))
}

/// Persistent variables of every state, by state path (they survive between runs of a state).
pub type Persistent = Arc<Mutex<HashMap<String, Py<PyDict>>>>;

/// `self` of a running script.
#[pyclass(name = "State", module = "rafcon_rs")]
pub struct StateProxy {
    pub ctx: ScriptContext,
    pub inputs: Py<PyDict>,
    pub outputs: Py<PyDict>,
    pub persistent: Persistent,
    pub logger: OnceLock<Py<PyAny>>,
}

fn ports_dict<'py>(
    py: Python<'py>,
    ports: &rafcon_model::IdMap<rafcon_model::DataPortId, rafcon_model::DataPort>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in ports.values() {
        let proxy = PortProxy {
            data_port_id: p.id.0,
            name: p.name.clone(),
            data_type: p.data_type.clone(),
            default: p.default_value.clone(),
        };
        d.set_item(p.id.0, Py::new(py, proxy)?)?;
    }
    Ok(d)
}

#[pymethods]
impl StateProxy {
    #[getter]
    fn name(&self) -> &str {
        &self.ctx.state().name
    }

    #[getter]
    fn state_id(&self) -> &str {
        self.ctx.state().id.as_str()
    }

    #[getter]
    fn description(&self) -> Option<&str> {
        self.ctx.state().effective_description()
    }

    #[getter]
    fn semantic_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.ctx.state().semantic_data, false)
    }

    #[getter]
    fn logger(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Some(l) = self.logger.get() {
            return Ok(l.clone_ref(py));
        }
        let name = format!("rafcon.{}", self.ctx.state().name);
        let l = py.import("logging")?.getattr("getLogger")?.call1((name,))?.unbind();
        Ok(self.logger.get_or_init(|| l).clone_ref(py))
    }

    #[getter]
    fn preempted(&self) -> bool {
        self.ctx.preempted()
    }

    #[getter]
    fn paused(&self) -> bool {
        self.ctx.paused()
    }

    #[getter]
    fn started(&self) -> bool {
        self.ctx.started()
    }

    /// Sleeps up to `time` seconds (forever if None), returning True at once when preempted.
    #[pyo3(signature = (time = None))]
    fn preemptive_wait(&self, py: Python<'_>, time: Option<f64>) -> bool {
        let ctx = self.ctx.clone();
        py.detach(move || ctx.preemptive_wait(secs(time)))
    }

    #[pyo3(signature = (timeout = None))]
    fn wait_for_interruption(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        let ctx = self.ctx.clone();
        py.detach(move || ctx.wait_for_interruption(secs(timeout)))
    }

    #[pyo3(signature = (timeout = None))]
    fn wait_for_unpause(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        let ctx = self.ctx.clone();
        py.detach(move || ctx.wait_for_unpause(secs(timeout)))
    }

    #[getter]
    fn persistent_variables(&self, py: Python<'_>) -> Py<PyDict> {
        let key = self.ctx.persistence_key();
        let mut map = self.persistent.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        map.entry(key).or_insert_with(|| PyDict::new(py).unbind()).clone_ref(py)
    }

    #[getter]
    fn input_data(&self, py: Python<'_>) -> Py<PyDict> {
        self.inputs.clone_ref(py)
    }

    #[getter]
    fn output_data(&self, py: Python<'_>) -> Py<PyDict> {
        self.outputs.clone_ref(py)
    }

    #[getter]
    fn outcomes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for o in self.ctx.state().outcomes.values() {
            d.set_item(o.id.0, Py::new(py, OutcomeProxy::from(o))?)?;
        }
        Ok(d)
    }

    #[getter]
    fn input_data_ports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ports_dict(py, &self.ctx.state().input_data_ports)
    }

    #[getter]
    fn output_data_ports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ports_dict(py, &self.ctx.state().output_data_ports)
    }

    /// None while the state runs (RAFCON sets it when the state finishes).
    #[getter]
    fn final_outcome(&self) -> Option<OutcomeProxy> {
        None
    }

    #[getter]
    fn parent(&self) -> Option<StateInfo> {
        StateInfo::parent_of(&self.ctx)
    }

    #[pyo3(signature = (by_name = false))]
    fn get_path(&self, by_name: bool) -> String {
        if by_name { self.ctx.path_names() } else { self.ctx.path().to_string() }
    }

    fn get_previously_executed_state(&self) -> Option<StateInfo> {
        let state = self.ctx.previously_executed_state()?.clone();
        Some(StateInfo::detached(state))
    }

    // Decider extras (spec 4.4).

    fn get_outcome_for_state_name(&self, name: &str) -> Option<OutcomeProxy> {
        self.ctx.decider()?.outcome_for_state_name(name).map(OutcomeProxy::from)
    }

    fn get_outcome_for_state_id(&self, state_id: &str) -> Option<OutcomeProxy> {
        self.ctx.decider()?.outcome_for_state_id(state_id).map(OutcomeProxy::from)
    }

    fn get_errors_for_state_name<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.ctx.decider().and_then(|d| d.errors_for_state_name(name)) {
            Some(v) => Ok(Some(to_py(py, v, false)?)),
            None => Ok(None),
        }
    }

    fn get_errors_for_state_id<'py>(&self, py: Python<'py>, state_id: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.ctx.decider().and_then(|d| d.errors_for_state_id(state_id)) {
            Some(v) => Ok(Some(to_py(py, v, false)?)),
            None => Ok(None),
        }
    }

    /// Child id → (name, Outcome) of the barrier's children.
    #[getter]
    fn final_outcomes_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(info) = self.ctx.decider() {
            for r in &info.results {
                d.set_item(r.state_id.as_str(), (r.name.as_str(), Py::new(py, OutcomeProxy::from(&r.outcome))?))?;
            }
        }
        Ok(d)
    }

    /// Child id → (name, error) of the barrier's children that aborted with an error.
    #[getter]
    fn child_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(info) = self.ctx.decider() {
            for r in &info.results {
                if let Some(e) = &r.error {
                    d.set_item(r.state_id.as_str(), (r.name.as_str(), to_py(py, e, false)?))?;
                }
            }
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = self.ctx.state();
        format!("{} {:?} [{}]", s.state_type().class_name(), s.name, s.id)
    }
}

/// `gvm` of a script: spec 4.5 on the engine's global variable manager.
#[pyclass(name = "GlobalVariableManager", module = "rafcon_rs", frozen)]
pub struct GvmProxy {
    pub gvm: Arc<GlobalVariableManager>,
}

fn key_of(key: &Bound<'_, PyAny>) -> PyResult<String> {
    match key.cast::<PyString>() {
        Ok(s) => Ok(s.to_string()),
        Err(_) => Ok(key.str()?.to_string()),
    }
}

fn gvm_err(e: GvmError) -> PyErr {
    match e {
        GvmError::WrongType { .. } => PyTypeError::new_err(e.to_string()),
        GvmError::Missing(_) => PyAttributeError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

fn data_type_of(t: &Bound<'_, PyAny>) -> PyResult<DataType> {
    if let Ok(t) = t.cast::<PyType>() {
        return Ok(DataType::new(&type_name(t)));
    }
    Ok(DataType::new(&t.str()?.to_string()))
}

fn gvm_log(level: LogLevel, message: String) {
    log_line(level, Some("rafcon.core.global_variable_manager"), &message);
}

impl GvmProxy {
    /// RAFCON's type check, in Python terms: `None`, an untyped variable, the variable's type itself or a
    /// subclass of the value's type pass.
    fn type_ok(
        &self,
        py: Python<'_>,
        key: &str,
        value: &Bound<'_, PyAny>,
        data_type: Option<&DataType>,
    ) -> PyResult<()> {
        let eff = self.gvm.effective_type(key, data_type);
        if value.is_none() || eff.name() == "NoneType" {
            return Ok(());
        }
        let Some(t) = resolve_type(py, &eff) else { return Ok(()) };
        let own = value.get_type();
        let ok = t.is(&own) || t.cast::<PyType>().map(|t| t.is_subclass(&own).unwrap_or(false)).unwrap_or(true);
        if ok {
            Ok(())
        } else {
            Err(PyTypeError::new_err(format!(
                "the value for global variable {key:?} is of type {}, not of the variable's type {}",
                type_name(&own),
                eff
            )))
        }
    }
}

#[pymethods]
impl GvmProxy {
    #[pyo3(signature = (key, value, per_reference = false, access_key = None, data_type = None))]
    fn set_variable(
        &self,
        py: Python<'_>,
        key: &Bound<'_, PyAny>,
        value: &Bound<'_, PyAny>,
        per_reference: bool,
        access_key: Option<String>,
        data_type: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let key = key_of(key)?;
        let data_type = data_type.filter(|t| !t.is_none()).map(data_type_of).transpose()?;
        self.type_ok(py, &key, value, data_type.as_ref())?;
        let stored = if per_reference { from_py(value) } else { from_py(&deepcopy(value)?) };
        let opts = SetOptions { per_reference, access_key, data_type, type_checked: true };
        let gvm = self.gvm.clone();
        py.detach(move || gvm.set_variable(&key, stored, opts)).map_err(gvm_err)
    }

    #[pyo3(signature = (key, per_reference = None, access_key = None, default = None))]
    fn get_variable<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'py, PyAny>,
        per_reference: Option<bool>,
        access_key: Option<String>,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let key = key_of(key)?;
        let gvm = self.gvm.clone();
        let got = py.detach(move || gvm.get_variable(&key, per_reference, access_key.as_deref())).map_err(gvm_err)?;
        match got {
            None => Ok(default.unwrap_or_else(|| py.None().into_bound(py))),
            Some((v, by_reference)) => to_py(py, &v, !by_reference),
        }
    }

    fn variable_exist(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.gvm.variable_exists(&key_of(key)?))
    }

    fn variable_exists(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        self.variable_exist(key)
    }

    fn __contains__(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        self.variable_exist(key)
    }

    fn delete_variable(&self, key: &Bound<'_, PyAny>) -> PyResult<()> {
        self.gvm.delete_variable(&key_of(key)?).map_err(gvm_err)
    }

    /// A new access key, or False (already locked and not blocking, or missing).
    #[pyo3(signature = (key, block = false))]
    fn lock_variable<'py>(&self, py: Python<'py>, key: &Bound<'py, PyAny>, block: bool) -> PyResult<Bound<'py, PyAny>> {
        let key = key_of(key)?;
        if !self.gvm.variable_exists(&key) {
            gvm_log(LogLevel::ERROR, format!("global variable {key:?} does not exist and cannot be locked"));
            return Ok(pyo3::types::PyBool::new(py, false).to_owned().into_any());
        }
        let gvm = self.gvm.clone();
        let k = key.clone();
        match py.detach(move || gvm.lock_variable(&k, block, None)) {
            Some(access) => Ok(PyString::new(py, &access).into_any()),
            None => {
                gvm_log(LogLevel::WARNING, format!("global variable {key:?} is already locked"));
                Ok(pyo3::types::PyBool::new(py, false).to_owned().into_any())
            }
        }
    }

    #[pyo3(signature = (key, access_key, force = false))]
    fn unlock_variable(&self, key: &Bound<'_, PyAny>, access_key: &str, force: bool) -> PyResult<bool> {
        match self.gvm.unlock_variable(&key_of(key)?, access_key, force) {
            Ok(()) => Ok(true),
            Err(e @ (GvmError::NotLocked(_) | GvmError::Missing(_))) => {
                gvm_log(LogLevel::ERROR, e.to_string());
                Ok(false)
            }
            Err(e) => Err(gvm_err(e)),
        }
    }

    fn set_locked_variable(
        &self,
        py: Python<'_>,
        key: &Bound<'_, PyAny>,
        access_key: String,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        self.set_variable(py, key, value, false, Some(access_key), None)
    }

    fn get_locked_variable<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'py, PyAny>,
        access_key: String,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.get_variable(py, key, Some(false), Some(access_key), None)
    }

    fn is_locked(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.gvm.is_locked(&key_of(key)?))
    }

    fn get_all_keys(&self) -> Vec<String> {
        self.gvm.get_all_keys()
    }

    fn get_all_keys_starting_with(&self, start_key: &str) -> Vec<String> {
        self.gvm.get_all_keys_starting_with(start_key)
    }

    fn get_data_type<'py>(&self, py: Python<'py>, key: &Bound<'py, PyAny>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(self.gvm.get_data_type(&key_of(key)?).and_then(|t| resolve_type(py, &t)))
    }

    fn data_type_exist(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.gvm.get_data_type(&key_of(key)?).is_some())
    }

    fn get_representation(&self, key: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
        Ok(self.gvm.get(&key_of(key)?).map(|v| v.repr()))
    }

    fn reset(&self) {
        self.gvm.clear();
    }

    fn destroy_all_variables(&self) {
        self.gvm.clear();
    }

    fn __repr__(&self) -> String {
        format!("GlobalVariableManager({} variables)", self.gvm.get_all_keys().len())
    }
}
