//! The crate's entry points: what the Rust module `rafcon_rs._native` holds (in both modes, init.rs), and
//! starting Python for Rust callers — [`init_python`], [`PythonHost::new`] and [`PythonHost::shared`], the
//! script checks, [`report`]. The top of the crate: it names the modules whose functions it registers;
//! nothing names it (code that Python calls needs no start, init.rs's `ready` sets it up).

use crate::env::{self, PythonReport};
use crate::errors::PreemptedError;
use crate::host::{self, CompileError, PythonHost};
use crate::init::{self, InitError};
use crate::proxy::{self, OutStream};
use crate::{api, doc, libraries, run, sources, state};
use pyo3::prelude::*;
use pyo3::types::PyModule;
use rafcon_model::{Diagnostic, StateMachine, StatePath};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// Fills the extension module `rafcon_rs._native` (crates/rafcon-py's `#[pymodule]`).
pub fn extension_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    init::set_extension();
    register_native(m.py(), m)?;
    m.add("EMBEDDED", false)?;
    Ok(())
}

/// Starts (embedded) or finds (extension) the interpreter once per process and sets it up (init.rs).
pub fn init_python() -> Result<(), InitError> {
    init::start(register_native)
}

impl PythonHost {
    /// Starts the interpreter (once per process) and returns a host.
    pub fn new() -> Result<PythonHost, InitError> {
        PythonHost::after(init_python)
    }

    /// The process-wide host.
    pub fn shared() -> Result<Arc<PythonHost>, InitError> {
        PythonHost::shared_after(init_python)
    }
}

/// Compiles `source` as RAFCON does when the state runs (`rafcon validate`): `None` if it compiles.
pub fn compile_error(source: &str, filename: &str) -> Result<Option<CompileError>, InitError> {
    host::compile_error_after(init_python, source, filename)
}

/// Every script of the machine (library contents included) that does not compile, as an error; one
/// warning if Python cannot be started.
pub fn script_diagnostics(sm: &StateMachine, folders: &HashMap<StatePath, PathBuf>) -> Vec<Diagnostic> {
    host::script_diagnostics_after(init_python, sm, folders)
}

/// Starts the interpreter (if it is not yet) and asks it about its environment.
pub fn report() -> Result<PythonReport, InitError> {
    init_python()?;
    Python::attach(env::ask).map_err(|e| InitError::Setup(e.to_string()))
}

/// The functions and classes of `rafcon_rs._native`, in both modes.
fn register_native(py: Python<'_>, m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(pyo3::wrap_pyfunction!(proxy::emit_log, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::gvm, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::control_machine, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::machine_mode, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::python_type, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::current_machine, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(sources::embedded_source, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::ask_dialog, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::root_object, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::object_at, m)?)?;
    for f in [
        pyo3::wrap_pyfunction!(api::load, m)?,
        pyo3::wrap_pyfunction!(api::save, m)?,
        pyo3::wrap_pyfunction!(api::validate, m)?,
        pyo3::wrap_pyfunction!(api::set_header, m)?,
        pyo3::wrap_pyfunction!(api::storage_id, m)?,
        pyo3::wrap_pyfunction!(api::load_yaml, m)?,
        pyo3::wrap_pyfunction!(api::resolve_path, m)?,
        pyo3::wrap_pyfunction!(api::machine_json, m)?,
        pyo3::wrap_pyfunction!(api::undo, m)?,
        pyo3::wrap_pyfunction!(api::keep_history, m)?,
        pyo3::wrap_pyfunction!(api::doc_status, m)?,
        pyo3::wrap_pyfunction!(api::doc_header, m)?,
        pyo3::wrap_pyfunction!(api::set_machine, m)?,
        pyo3::wrap_pyfunction!(libraries::set_library_roots, m)?,
        pyo3::wrap_pyfunction!(libraries::library_roots, m)?,
        pyo3::wrap_pyfunction!(libraries::libraries, m)?,
        pyo3::wrap_pyfunction!(libraries::library_folder, m)?,
        pyo3::wrap_pyfunction!(libraries::refresh_libraries, m)?,
        pyo3::wrap_pyfunction!(run::start, m)?,
    ] {
        m.add_function(f)?;
    }
    m.add_class::<doc::Doc>()?;
    m.add_class::<run::Execution>()?;
    m.add_class::<OutStream>()?;
    m.add_class::<proxy::GvmProxy>()?;
    m.add_class::<state::StateCore>()?;
    m.add_class::<state::StateEvent>()?;
    m.add("PreemptedError", py.get_type::<PreemptedError>())?;
    Ok(())
}
