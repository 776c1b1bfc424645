//! Starting the embedded interpreter: the Python this crate was built against (found through the rpath and
//! `program_name`, no environment variables needed), with RAFCON's logging level `VERBOSE`, `print`
//! routed to the engine's log, and a small `rafcon` shim for scripts that import RAFCON.

use crate::proxy::{self, OutStream};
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

/// The interpreter PyO3 was built against (`sys.executable` of the build).
pub fn build_python() -> &'static str {
    option_env!("RAFCON_EMBED_PYTHON_EXE").unwrap_or("python3")
}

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
        // standard library (stack notes G2).
        let exe = CString::new(build_python()).map_err(|e| e.to_string())?;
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

const BOOTSTRAP: &str = r#"
import logging, sys, types
import _rafcon_rs

VERBOSE = 5
logging.addLevelName(VERBOSE, "VERBOSE")
if not hasattr(logging.Logger, "verbose"):
    def _verbose(self, msg, *args, **kwargs):
        if self.isEnabledFor(VERBOSE):
            self._log(VERBOSE, msg, args, **kwargs)
    logging.Logger.verbose = _verbose
logging.VERBOSE = VERBOSE

class _EngineHandler(logging.Handler):
    """Forwards log records to the engine, tagged with the state running in the emitting thread."""
    def emit(self, record):
        try:
            msg = self.format(record)
        except Exception:
            msg = str(record.msg)
        _rafcon_rs.emit_log(record.levelno, record.name, msg)

_handler = _EngineHandler()
_handler.setFormatter(logging.Formatter("%(message)s"))
_root = logging.getLogger()
_root.addHandler(_handler)
if _root.level == logging.NOTSET or _root.level > logging.WARNING:
    _root.setLevel(logging.WARNING)
logging.getLogger("rafcon").setLevel(VERBOSE)
logging.captureWarnings(True)

sys.stdout = _rafcon_rs.OutStream(False)
sys.stderr = _rafcon_rs.OutStream(True)

_DYNAMIC_NAMES = {"globals", "vars", "locals", "exec", "eval", "__file__", "__builtins__", "__import__",
                  "setattr", "delattr", "sys"}


def _definitions_only(source):
    """True if running the module again would give the same globals: its body only imports modules and
    defines undecorated functions with constant defaults, and no code can rebind a global, reach the
    globals dict, use __file__ or change a function object."""
    import ast
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return False
    functions = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, ast.FunctionDef) and not node.decorator_list and node.returns is None:
            a = node.args
            defaults = list(a.defaults) + [d for d in a.kw_defaults if d is not None]
            annotated = [x for x in a.posonlyargs + a.args + a.kwonlyargs if x.annotation is not None]
            if a.vararg is not None and a.vararg.annotation is not None:
                annotated.append(a.vararg)
            if a.kwarg is not None and a.kwarg.annotation is not None:
                annotated.append(a.kwarg)
            if not annotated and all(isinstance(d, ast.Constant) for d in defaults):
                functions.add(node.name)
                continue
        return False
    for node in ast.walk(tree):
        if isinstance(node, (ast.Global, ast.Nonlocal)):
            return False
        if isinstance(node, ast.Name) and node.id in _DYNAMIC_NAMES:
            return False
        if isinstance(node, ast.Attribute) and node.attr.startswith("__"):
            return False
        if (isinstance(node, ast.Attribute) and isinstance(node.ctx, (ast.Store, ast.Del))
                and isinstance(node.value, ast.Name) and node.value.id in functions):
            return False
    return True


_rafcon_rs.definitions_only = _definitions_only


def _install_rafcon_shim():
    """A few of RAFCON's own modules that real state machines import, unless RAFCON itself is installed."""
    import importlib.util
    try:
        if importlib.util.find_spec("rafcon") is not None:
            return
    except (ImportError, ValueError):
        pass
    def module(name, **attrs):
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        m.__rafcon_rs_shim__ = True
        sys.modules[name] = m
        parent, _, child = name.rpartition(".")
        if parent:
            setattr(sys.modules[parent], child, m)
        return m
    class RAFCONDeprecationWarning(DeprecationWarning):
        pass
    def get_logger(name):
        return logging.getLogger(name if name.startswith("rafcon") else "rafcon." + name)
    module("rafcon", __path__=[], __version__="2.4.0")
    module("rafcon.utils", __path__=[])
    module("rafcon.utils.log", get_logger=get_logger, RAFCONDeprecationWarning=RAFCONDeprecationWarning,
           VERBOSE=VERBOSE)
    module("rafcon.utils.constants", RAFCON_TEMP_PATH_BASE=__import__("tempfile").gettempdir(),
           BY_EXECUTION_TRIGGERED_OBSERVABLE_STATE_METHODS=[])
    module("rafcon.core", __path__=[])
    class ExecutionEngine:
        """What scripts use of RAFCON's execution engine: stopping their own machine."""
        def stop(self):
            _rafcon_rs.stop_current_machine()
        def pause(self):
            logging.getLogger("rafcon.core.execution.execution_engine").warning(
                "pause() from a script is not supported by rafcon-rs; the machine keeps running")
    module("rafcon.core.singleton", global_variable_manager=_rafcon_rs.process_gvm(),
           state_machine_execution_engine=ExecutionEngine())
    module("rafcon.core.states", __path__=[])
    # States a script makes and adds to its parent (`self.parent.add_state(ExecutionState("x"))`): plain
    # descriptions, turned into a state of the machine by add_state.
    import random, string
    class State:
        _rafcon_rs_type = None
        def __init__(self, name=None, state_id=None, input_data_ports=None, output_data_ports=None,
                     income=None, outcomes=None, **ignored):
            self.name = name if name is not None else "new state"
            self.state_id = state_id or "".join(random.choice(string.ascii_uppercase) for _ in range(6))
            self.outcomes = {-2: "preempted", -1: "aborted", 0: "success"}
            if outcomes:
                self.outcomes = {-2: "preempted", -1: "aborted"}
                for o in (outcomes.values() if isinstance(outcomes, dict) else outcomes):
                    self.outcomes[o.outcome_id] = o.name
            self.input_data_ports = {}
            self.output_data_ports = {}
            self.script_text = None
        def add_outcome(self, name, outcome_id=None):
            if outcome_id is None:
                outcome_id = max([o for o in self.outcomes if o >= 0], default=-1) + 1
            self.outcomes[outcome_id] = name
            return outcome_id
        def _port_id(self, data_port_id):
            if data_port_id is not None:
                return data_port_id
            used = list(self.input_data_ports) + list(self.output_data_ports)
            return max(used, default=-1) + 1
        def add_input_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
            pid = self._port_id(data_port_id)
            self.input_data_ports[pid] = (name, _type_name(data_type), default_value)
            return pid
        def add_output_data_port(self, name, data_type=None, default_value=None, data_port_id=None):
            pid = self._port_id(data_port_id)
            self.output_data_ports[pid] = (name, _type_name(data_type), default_value)
            return pid
    def _type_name(t):
        if t is None:
            return "object"
        return t if isinstance(t, str) else getattr(t, "__name__", str(t))
    class ExecutionState(State):
        _rafcon_rs_type = "ExecutionState"
    class HierarchyState(State):
        _rafcon_rs_type = "HierarchyState"
    class BarrierConcurrencyState(State):
        _rafcon_rs_type = "BarrierConcurrencyState"
    class PreemptiveConcurrencyState(State):
        _rafcon_rs_type = "PreemptiveConcurrencyState"
    class LibraryState(State):
        _rafcon_rs_type = "LibraryState"
        def __init__(self, library_path=None, library_name=None, version=None, state_name=None, state_id=None,
                     **ignored):
            State.__init__(self, state_name or library_name, state_id)
            self.library_path = library_path
            self.library_name = library_name
    module("rafcon.core.states.state", State=State)
    module("rafcon.core.states.execution_state", ExecutionState=ExecutionState)
    module("rafcon.core.states.hierarchy_state", HierarchyState=HierarchyState)
    module("rafcon.core.states.barrier_concurrency_state", BarrierConcurrencyState=BarrierConcurrencyState)
    module("rafcon.core.states.preemptive_concurrency_state", PreemptiveConcurrencyState=PreemptiveConcurrencyState)
    module("rafcon.core.states.library_state", LibraryState=LibraryState)

_install_rafcon_shim()

# The interpreter's own objects live as long as the process: keep them out of every future collection.
import gc
gc.freeze()
"#;

fn setup(py: Python<'_>) -> PyResult<()> {
    let m = PyModule::new(py, "_rafcon_rs")?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::emit_log, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::process_gvm, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::stop_current_machine, &m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(proxy::ask_dialog, &m)?)?;
    m.add_class::<OutStream>()?;
    m.add("PreemptedError", py.get_type::<PreemptedError>())?;
    crate::interrupt::install(py, &m)?;
    py.import("sys")?.getattr("modules")?.set_item("_rafcon_rs", &m)?;
    let code = CString::new(BOOTSTRAP).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let globals = pyo3::types::PyDict::new(py);
    py.run(&code, Some(&globals), None)
}
