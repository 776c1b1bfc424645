//! The Python objects a script sees: `self` (spec 4.4), `gvm` (spec 4.5), outcome objects, and the
//! `sys.stdout`/`sys.stderr` replacement that turns `print` into log lines of the running state.

use crate::convert::{deepcopy, from_py, resolve_type, to_py, type_name};
use pyo3::exceptions::{PyAttributeError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyType};
use rafcon_engine::{GlobalVariableManager, GvmError, LogLevel, ScriptContext, SetOptions};
use rafcon_model::{DataType, Outcome, State, Value};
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
        Some(ctx) => match logger {
            Some(l) => ctx.log_as(l, level, message),
            None => ctx.log(level, message),
        },
        None => eprintln!("{:>8} - {}:  {message}", level.name(), logger.unwrap_or("python")),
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

/// A state other than the running one (`self.parent`, `get_previously_executed_state()`).
#[pyclass(name = "StateInfo", module = "rafcon_rs", frozen)]
pub struct StateInfo {
    state: Arc<State>,
    path: String,
    /// The running child whose parent this is (for the live preempted flag).
    child: Option<ScriptContext>,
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
        self.child.as_ref().is_some_and(|c| c.parent_preempted())
    }

    #[pyo3(signature = (by_name = false))]
    fn get_path(&self, by_name: bool) -> String {
        let _ = by_name;
        self.path.clone()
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
        let state = self.ctx.parent_state()?.clone();
        let path = self.ctx.parent_path().map(|p| p.to_string()).unwrap_or_default();
        Some(StateInfo { state, path, child: Some(self.ctx.clone()) })
    }

    #[pyo3(signature = (by_name = false))]
    fn get_path(&self, by_name: bool) -> String {
        if by_name { self.ctx.path_names() } else { self.ctx.path().to_string() }
    }

    fn get_previously_executed_state(&self) -> Option<StateInfo> {
        let state = self.ctx.previously_executed_state()?.clone();
        Some(StateInfo { state, path: String::new(), child: None })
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
