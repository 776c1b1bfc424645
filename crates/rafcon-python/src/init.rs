//! Python for the script host, in one of two modes.
//!
//! * **Embedded** (the `rafcon` binary): starts the Python this crate was built against (found through the
//!   rpath and `program_name`, no environment variables needed), in the user's virtual environment when
//!   there is one (env.rs); then makes the Rust module `rafcon_rs._native` (filled by module.rs), installs
//!   the import hook that serves `rafcon_rs` and the `rafcon.*` modules from the embedded sources
//!   (python/rafcon_rs), and runs `rafcon_rs._bootstrap` (RAFCON's logging level `VERBOSE`, `print` routed
//!   to the engine's log).
//! * **Extension** (the Python package, crates/rafcon-py): the interpreter is the one that imported
//!   `rafcon_rs._native` ([`extension_module`](crate::extension_module) fills that module);
//!   `rafcon_rs/__init__.py` installs the import hook reading the package's files. Only the `rafcon` command
//!   ([`set_command_mode`]) routes `print` and logging to the engine's log as the binary does; a program
//!   using the API keeps its own `sys.stdout` and logging configuration.

use crate::env;
use crate::{interrupt, sources};
use pyo3::exceptions::PyRuntimeError;
#[cfg(not(Py_LIMITED_API))]
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::types::PyModule;
use std::ffi::CString;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// Why the interpreter could not be started.
#[derive(Debug, Clone, thiserror::Error)]
pub enum InitError {
    #[error("the embedded Python could not be started: {0}")]
    Start(String),
    #[error("setting up the embedded Python failed: {0}")]
    Setup(String),
}

static START: OnceLock<Result<(), InitError>> = OnceLock::new();

/// Set when the extension module was imported: Python runs already, this crate lives in it.
static EXTENSION: AtomicBool = AtomicBool::new(false);
/// Set by the `rafcon` command of the Python package: scripts print into the engine's log.
static COMMAND: AtomicBool = AtomicBool::new(false);

/// Whether this crate runs inside a Python that imported the extension module (not the binary's own).
pub fn is_extension() -> bool {
    EXTENSION.load(Ordering::SeqCst)
}

/// A program uses the package's API in this process (the extension, without the `rafcon` command): the
/// engine's own log lines go to Python's `logging`.
pub fn library_mode() -> bool {
    is_extension() && !COMMAND.load(Ordering::SeqCst)
}

/// The `rafcon` command runs in this process (from the Python package): `print` and logging of scripts go
/// to the engine's log as in the binary. Call before the first script host is made.
pub fn set_command_mode() {
    COMMAND.store(true, Ordering::SeqCst);
}

/// Marks this process as one whose Python imported the extension module (module.rs fills it).
pub(crate) fn set_extension() {
    EXTENSION.store(true, Ordering::SeqCst);
}

/// What fills `rafcon_rs._native` with its functions and classes (module.rs).
pub type FillNative = fn(Python<'_>, &Bound<'_, PyModule>) -> PyResult<()>;

/// Starts (embedded) or finds (extension) the interpreter once per process and sets it up, the embedded
/// module filled by `fill`. Signals stay with Rust in the binary (the CLI handles Ctrl-C); the GIL is
/// released afterwards. Rust callers use [`init_python`](crate::init_python) (module.rs).
pub fn start(fill: FillNative) -> Result<(), InitError> {
    START
        .get_or_init(|| {
            if is_extension() {
                return setup_extension_once();
            }
            // SAFETY: runs once, before any other use of the interpreter by this crate; the config struct
            // is initialised by CPython before it is read and cleared afterwards.
            unsafe { start_interpreter() }.map_err(InitError::Start)?;
            Python::attach(|py| setup(py, fill)).map_err(|e| InitError::Setup(e.to_string()))
        })
        .clone()
}

/// For code that Python calls (`rafcon_rs._native`): the interpreter runs, so it only needs to be set up —
/// the extension at its first use; the embedded one was by [`start`] before any Python code ran.
pub fn ready() -> Result<(), InitError> {
    if is_extension() {
        return START.get_or_init(setup_extension_once).clone();
    }
    START.get().cloned().unwrap_or_else(|| Err(InitError::Start("the embedded Python was not started".into())))
}

fn setup_extension_once() -> Result<(), InitError> {
    Python::attach(setup_extension).map_err(|e| InitError::Setup(e.to_string()))
}

#[cfg(Py_LIMITED_API)]
unsafe fn start_interpreter() -> Result<(), String> {
    Err("this build of rafcon-rs is a Python extension module: import it from Python".into())
}

#[cfg(not(Py_LIMITED_API))]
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

/// The extension's set-up when the first script host is made: `time.sleep` interruptible, the bootstrap
/// (the import hook is installed by `rafcon_rs/__init__.py`).
fn setup_extension(py: Python<'_>) -> PyResult<()> {
    let m = py.import("rafcon_rs._native")?;
    interrupt::install(py, &m)?;
    let command = COMMAND.load(Ordering::SeqCst);
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("command", command)?;
    py.import("rafcon_rs._bootstrap")?.getattr("setup")?.call((), Some(&kwargs))?;
    Ok(())
}

/// The binary's set-up: the module, the import hook over the embedded sources, the bootstrap.
fn setup(py: Python<'_>, fill: FillNative) -> PyResult<()> {
    let m = PyModule::new(py, "rafcon_rs._native")?;
    fill(py, &m)?;
    m.add("EMBEDDED", true)?;
    interrupt::install(py, &m)?;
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
