//! The Python objects a script sees besides its state objects (state.rs): `gvm` (spec 4.5), the engine
//! controls of `rafcon.core.singleton`, and the `sys.stdout`/`sys.stderr` replacement that turns `print`
//! into log lines of the running state.

use crate::convert::{deepcopy, from_py, resolve_type, to_py, type_name};
use crate::errors::value_error;
use pyo3::exceptions::{PyAttributeError, PyKeyError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyType};
use rafcon_engine::{GlobalVariableManager, GvmError, LogLevel, MachineControl, ScriptContext, SetOptions};
use rafcon_model::DataType;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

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

/// The context of the state whose script runs on this thread, if any.
pub fn current_context() -> Option<ScriptContext> {
    with_current(|c| c.cloned())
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

/// Persistent variables of every state, by state path (they survive between runs of a state).
pub type Persistent = Arc<Mutex<HashMap<String, Py<PyDict>>>>;

/// The global variable manager every script of this process shares (also offered to engines).
pub fn shared_gvm() -> Arc<GlobalVariableManager> {
    static GVM: OnceLock<Arc<GlobalVariableManager>> = OnceLock::new();
    GVM.get_or_init(|| Arc::new(GlobalVariableManager::new())).clone()
}

/// `rafcon.core.singleton.global_variable_manager`: the global variables of the machine whose state calls
/// it, outside a script the process's.
#[pyfunction]
pub fn gvm() -> GvmProxy {
    GvmProxy { gvm: None }
}

/// `rafcon.core.singleton.state_machine_execution_engine`'s controls on the machine of the state running on
/// this thread (`pause`, `start`, `step_mode`, `stop`); `false` if no state runs on this thread.
#[pyfunction]
pub fn control_machine(command: &str) -> PyResult<bool> {
    let control = match command {
        "pause" => MachineControl::Pause,
        "start" => MachineControl::Resume,
        "step_mode" => MachineControl::StepMode,
        "stop" => MachineControl::Stop,
        other => return Err(value_error(format!("unknown engine control {other:?}"))),
    };
    Ok(with_current(|ctx| match ctx {
        Some(ctx) => {
            ctx.control_machine(control);
            true
        }
        None => false,
    }))
}

/// `rafcon_rs.ask_dialog(title, text, options, entry=None, checkboxes=())`, for the generic dialog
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

/// The engine mode of the calling state's machine (`STARTED`, `PAUSED`, ...), `None` outside a script.
#[pyfunction]
pub fn machine_mode() -> Option<&'static str> {
    with_current(|ctx| ctx.map(|c| c.machine_mode().name()))
}

/// `gvm` of a script: spec 4.5 on the engine's global variable manager.
#[pyclass(name = "GlobalVariableManager", module = "rafcon.core.global_variable_manager", frozen)]
pub struct GvmProxy {
    /// `None`: the calling state's machine's, else the process's (`rafcon.core.singleton`).
    pub gvm: Option<Arc<GlobalVariableManager>>,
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
        GvmError::NeverSet(key) => PyKeyError::new_err(key),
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
    fn gvm(&self) -> Arc<GlobalVariableManager> {
        match &self.gvm {
            Some(g) => g.clone(),
            None => with_current(|c| c.map(|c| c.gvm().clone())).unwrap_or_else(shared_gvm),
        }
    }

    /// RAFCON's type check, in Python terms: `None`, an untyped variable, the variable's type itself or a
    /// subclass of the value's type pass.
    fn type_ok(
        &self,
        py: Python<'_>,
        key: &str,
        value: &Bound<'_, PyAny>,
        data_type: Option<&DataType>,
    ) -> PyResult<()> {
        let eff = self.gvm().effective_type(key, data_type);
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
        let gvm = self.gvm();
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
        let gvm = self.gvm();
        let got = py.detach(move || gvm.get_variable(&key, per_reference, access_key.as_deref())).map_err(gvm_err)?;
        match got {
            None => Ok(default.unwrap_or_else(|| py.None().into_bound(py))),
            Some((v, by_reference)) => to_py(py, &v, !by_reference),
        }
    }

    fn variable_exist(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.gvm().variable_exists(&key_of(key)?))
    }

    fn variable_exists(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        self.variable_exist(key)
    }

    fn __contains__(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        self.variable_exist(key)
    }

    fn delete_variable(&self, key: &Bound<'_, PyAny>) -> PyResult<()> {
        self.gvm().delete_variable(&key_of(key)?).map_err(gvm_err)
    }

    /// A new access key, or False (already locked and not blocking, or missing).
    #[pyo3(signature = (key, block = false))]
    fn lock_variable<'py>(&self, py: Python<'py>, key: &Bound<'py, PyAny>, block: bool) -> PyResult<Bound<'py, PyAny>> {
        let key = key_of(key)?;
        if !self.gvm().variable_exists(&key) {
            gvm_log(LogLevel::ERROR, format!("global variable {key:?} does not exist and cannot be locked"));
            return Ok(pyo3::types::PyBool::new(py, false).to_owned().into_any());
        }
        let gvm = self.gvm();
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
    fn unlock_variable(&self, key: &Bound<'_, PyAny>, access_key: Option<&str>, force: bool) -> PyResult<bool> {
        // (None is no key: accepted with `force`, a wrong key without it)
        match self.gvm().unlock_variable(&key_of(key)?, access_key.unwrap_or_default(), force) {
            Ok(()) => Ok(true),
            Err(e @ GvmError::NotLocked(_)) => {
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
        Ok(self.gvm().is_locked(&key_of(key)?))
    }

    fn get_all_keys(&self) -> Vec<String> {
        self.gvm().get_all_keys()
    }

    fn get_all_keys_starting_with(&self, start_key: &str) -> Vec<String> {
        self.gvm().get_all_keys_starting_with(start_key)
    }

    fn get_data_type<'py>(&self, py: Python<'py>, key: &Bound<'py, PyAny>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(self.gvm().get_data_type(&key_of(key)?).and_then(|t| resolve_type(py, &t)))
    }

    fn data_type_exist(&self, key: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.gvm().get_data_type(&key_of(key)?).is_some())
    }

    /// The stored object itself (not a copy, not a string), `None` if missing.
    fn get_representation<'py>(&self, py: Python<'py>, key: &Bound<'py, PyAny>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.gvm().get(&key_of(key)?).map(|v| to_py(py, &v, false)).transpose()
    }

    fn reset(&self) {
        self.gvm().clear();
    }

    fn destroy_all_variables(&self) {
        self.gvm().clear();
    }

    fn __repr__(&self) -> String {
        format!("GlobalVariableManager({} variables)", self.gvm().get_all_keys().len())
    }
}
