//! Starting the embedded interpreter: the Python this crate was built against (found through the rpath and
//! `program_name`, no environment variables needed), in the user's virtual environment when there is one
//! (env.rs); then the Rust module `rafcon_rs._native`, the import hook that serves `rafcon_rs` and the
//! `rafcon.*` modules from the embedded sources (python/rafcon_rs), and `rafcon_rs._bootstrap` (RAFCON's
//! logging level `VERBOSE`, `print` routed to the engine's log).

use crate::env;
use crate::proxy::{self, OutStream};
use crate::{sources, state};
use pyo3::exceptions::PyRuntimeError;
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::types::PyModule;
use std::ffi::CString;
use std::sync::OnceLock;

pyo3::create_exception!(
    rafcon,
    PreemptedError,
    pyo3::exceptions::PyBaseException,
    "Raised into a script that keeps running after its state was preempted (the engine's escalation)."
);

/// Why the interpreter could not be started.
#[derive(Debug, Clone, thiserror::Error)]
pub enum InitError {
    #[error("the embedded Python could not be started: {0}")]
    Start(String),
    #[error("setting up the embedded Python failed: {0}")]
    Setup(String),
}

static START: OnceLock<Result<(), InitError>> = OnceLock::new();

/// Starts the interpreter once per process and sets it up. Signals stay with Rust (the CLI handles
/// Ctrl-C); the GIL is released afterwards.
pub fn init_python() -> Result<(), InitError> {
    START
        .get_or_init(|| {
            // SAFETY: runs once, before any other use of the interpreter by this crate; the config struct
            // is initialised by CPython before it is read and cleared afterwards.
            unsafe { start_interpreter() }.map_err(InitError::Start)?;
            Python::attach(setup).map_err(|e| InitError::Setup(e.to_string()))
        })
        .clone()
}

unsafe fn start_interpreter() -> Result<(), String> {
    // SAFETY (whole function): plain CPython start-up calls in the documented order.
    unsafe {
        if ffi::Py_IsInitialized() != 0 {
            return Ok(());
        }
        let mut cfg = std::mem::MaybeUninit::<ffi::PyConfig>::uninit();
        ffi::PyConfig_InitPythonConfig(cfg.as_mut_ptr());
        let mut cfg = cfg.assume_init();
        cfg.install_signal_handlers = 0;
        // Without program_name, CPython looks for `python3` on PATH and may take another installation's
        // standard library (stack notes G2). A venv's interpreter as program_name makes CPython read its
        // pyvenv.cfg, as the venv's own python does.
        let program = env::environment().program_name();
        let exe = CString::new(program.display().to_string()).map_err(|e| e.to_string())?;
        let st = ffi::PyConfig_SetBytesString(&mut cfg, &mut cfg.program_name, exe.as_ptr());
        if ffi::PyStatus_Exception(st) != 0 {
            ffi::PyConfig_Clear(&mut cfg);
            return Err("cannot set program_name".into());
        }
        let st = ffi::Py_InitializeFromConfig(&cfg);
        ffi::PyConfig_Clear(&mut cfg);
        if ffi::PyStatus_Exception(st) != 0 {
            return Err("Py_InitializeFromConfig failed".into());
        }
        // Release the GIL taken by initialisation; every use attaches.
        ffi::PyEval_SaveThread();
        Ok(())
    }
}

/// Where tracebacks say the embedded modules are.
const ORIGIN: &str = "<rafcon-rs>";

fn setup(py: Python<'_>) -> PyResult<()> {
    let m = PyModule::new(py, "rafcon_rs._native")?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::emit_log, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::gvm, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::control_machine, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::machine_mode, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::python_type, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(state::current_machine, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(sources::embedded_source, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::ask_dialog, &m)?)?;
    m.add_class::<OutStream>()?;
    m.add_class::<proxy::GvmProxy>()?;
    m.add_class::<state::StateCore>()?;
    m.add_class::<state::StateEvent>()?;
    m.add("PreemptedError", py.get_type::<PreemptedError>())?;
    crate::interrupt::install(py, &m)?;
    py.import("sys")?.getattr("modules")?.set_item("rafcon_rs._native", &m)?;
    // The import hook first: from then on `rafcon_rs` and `rafcon` come from the embedded sources.
    let text = sources::source("rafcon_rs/_importer.py")
        .ok_or_else(|| PyRuntimeError::new_err("the embedded Python sources lack rafcon_rs/_importer.py"))?;
    let code = CString::new(text).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let file =
        CString::new(format!("{ORIGIN}/rafcon_rs/_importer.py")).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let importer = PyModule::from_code(py, &code, &file, c"rafcon_rs._importer")?;
    importer.call_method1("install", (m.getattr("embedded_source")?, ORIGIN))?;
    let env = env::environment();
    let (site, isolated) = match &env.venv {
        Some(v) if v.used == Some(env::VenvUse::SitePackages) => {
            (Some(v.site_packages().display().to_string()), !v.include_system_site_packages)
        }
        _ => (None, false),
    };
    py.import("rafcon_rs._bootstrap")?.call_method1("setup", (site, isolated))?;
    Ok(())
}
