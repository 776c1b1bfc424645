//! The Python script host: compiles each distinct `script.py` text once, runs it in a fresh module for
//! every run (RAFCON's recompilation semantics: module globals are reset each run, edits take effect on the
//! next run), calls `execute(self, inputs, outputs, gvm)` and maps the result (spec 4.1–4.3).

use crate::convert::{from_py, py_str, to_py, type_name};
use crate::errors::PreemptedError;
use crate::init::InitError;
use crate::proxy::{self, GvmProxy, Persistent};
use crate::state::{Running, recycle, running_self};
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyModule, PyString};

use rafcon_engine::{GlobalVariableManager, LogLevel, ScriptCall, ScriptError, ScriptHost, ScriptOutcome};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{Diagnostic, Element, State, StateMachine, StatePath, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// Keeps a Python thread state for an engine thread from its first script until the thread ends.
/// Without it every `Python::attach` on a thread that Python did not create makes and destroys a thread
/// state (with its frame stack, an mmap), which costs more than running a small script.
struct ThreadStateKeeper {
    gstate: ffi::PyGILState_STATE,
    tstate: *mut ffi::PyThreadState,
}

impl Drop for ThreadStateKeeper {
    fn drop(&mut self) {
        // SAFETY: undoes `keep_thread_state` on the same thread, in reverse order; the interpreter is never
        // finalised while the process runs.
        unsafe {
            if ffi::Py_IsInitialized() != 0 {
                ffi::PyEval_RestoreThread(self.tstate);
                ffi::PyGILState_Release(self.gstate);
            }
        }
    }
}

thread_local! {
    static KEEPER: std::cell::RefCell<Option<ThreadStateKeeper>> = const { std::cell::RefCell::new(None) };
}

/// Gives this thread a lasting Python thread state (GIL released) from its first script on. Without it,
/// a branch's script would destroy its thread state when it returns, under the GIL (freeing its frame
/// stack unmaps memory, which interrupts every core): 99 preempted branches returning at once took twice
/// as long. The state goes when the thread ends (pool threads end after an idle timeout). Must not be
/// called with the GIL held.
fn keep_thread_state() {
    KEEPER.with(|k| {
        let mut k = k.borrow_mut();
        if k.is_none() {
            // SAFETY: the interpreter is initialised (the host exists) and this thread does not hold the
            // GIL; Ensure takes it (creating the thread state), SaveThread releases it and keeps the state.
            unsafe {
                let gstate = ffi::PyGILState_Ensure();
                let tstate = ffi::PyEval_SaveThread();
                *k = Some(ThreadStateKeeper { gstate, tstate });
            }
        }
    });
}

/// A compiled script text.
struct Compiled {
    code: Py<PyAny>,
    /// The file name the code was compiled with (the first state that used this text).
    filename: String,
    /// `__name__` and `__builtins__`: copied into fresh globals for every run.
    globals: Py<PyDict>,
    /// The module only imports and defines functions that cannot change its globals (see
    /// `_rafcon_rs_definitions_only` in init.rs): running it again would give the same globals, so the
    /// globals of its first run are reused.
    definitions_only: bool,
    reusable: Mutex<Option<Py<PyDict>>>,
}

/// Runs `script.py` files in the embedded CPython. One per process is enough; it is shared by every
/// branch of every engine.
pub struct PythonHost {
    /// By script text: states with the same text share the compiled code.
    compiled: Mutex<FxHashMap<Arc<str>, Arc<Compiled>>>,
    /// Port names as Python strings (their hashes are cached, so dict inserts are cheap).
    names: Mutex<FxHashMap<String, Py<PyString>>>,
    persistent: Persistent,
    gvm_proxies: Mutex<Vec<(Arc<GlobalVariableManager>, Py<GvmProxy>)>>,
    /// Without recompilation: each state's module globals, by machine run and state path.
    kept: Mutex<KeptModules>,
}

/// The modules kept for runs without recompilation; only the newest runs' are kept.
#[derive(Default)]
struct KeptModules {
    modules: HashMap<(u64, StatePath), Py<PyDict>>,
    runs: std::collections::VecDeque<u64>,
}

/// How many machine runs' modules are kept at once (several engines may run in one process).
const KEPT_RUNS: usize = 16;

static BUILTINS: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
static COMPILE: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static FORMAT_EXCEPTION: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static LINECACHE: PyOnceLock<Py<PyDict>> = PyOnceLock::new();

fn cached<'py>(
    cell: &'static PyOnceLock<Py<PyAny>>,
    py: Python<'py>,
    module: &str,
    attr: &str,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(cell.get_or_try_init(py, || py.import(module)?.getattr(attr).map(Bound::unbind))?.bind(py).clone())
}

impl PythonHost {
    /// A host for the interpreter that `start` started (init.rs); [`PythonHost::new`] (module.rs) starts it
    /// first.
    pub(crate) fn after(start: fn() -> Result<(), InitError>) -> Result<PythonHost, InitError> {
        start()?;
        Ok(PythonHost {
            compiled: Mutex::new(FxHashMap::default()),
            names: Mutex::new(FxHashMap::default()),
            persistent: Arc::new(Mutex::new(HashMap::new())),
            gvm_proxies: Mutex::new(Vec::new()),
            kept: Mutex::new(KeptModules::default()),
        })
    }

    /// The process-wide host, made at the first call after `start` ([`PythonHost::shared`] in module.rs, or
    /// [`init::ready`](crate::init::ready) from Python).
    pub(crate) fn shared_after(start: fn() -> Result<(), InitError>) -> Result<Arc<PythonHost>, InitError> {
        static HOST: OnceLock<Result<Arc<PythonHost>, InitError>> = OnceLock::new();
        HOST.get_or_init(|| PythonHost::after(start).map(Arc::new)).clone()
    }

    /// Sets the level of the `rafcon` Python loggers (state loggers are `rafcon.<state name>`).
    pub fn set_log_level(&self, level: LogLevel) {
        Python::attach(|py| {
            let _ = py
                .import("logging")
                .and_then(|l| l.getattr("getLogger")?.call1(("rafcon",))?.call_method1("setLevel", (level.0,)));
        });
    }

    fn compile<'f>(
        &self,
        py: Python<'_>,
        source: &Arc<str>,
        file: impl FnOnce() -> Option<&'f Path>,
        state: &State,
    ) -> PyResult<Arc<Compiled>> {
        // Fx-hashed: the text is hashed and compared on every run.
        let known = self.compiled.lock().unwrap_or_else(PoisonError::into_inner).get(&**source).cloned();
        match known {
            Some(c) => Ok(c),
            None => self.compile_new(py, source, file(), state),
        }
    }

    fn compile_new(
        &self,
        py: Python<'_>,
        source: &Arc<str>,
        file: Option<&Path>,
        state: &State,
    ) -> PyResult<Arc<Compiled>> {
        let filename = match file {
            Some(f) => f.display().to_string(),
            None => format!("<script of state {} ({})>", state.name, state.id),
        };
        let code = cached(&COMPILE, py, "builtins", "compile")?.call1((&**source, &filename, "exec", 0, true))?;
        // Tracebacks show the lines of the text that ran, even if the file changed or never existed.
        let lines = PyList::empty(py);
        for l in source.split_inclusive('\n') {
            lines.append(l)?;
        }
        if let Ok(cache) = LINECACHE.get_or_try_init(py, || {
            py.import("linecache")?.getattr("cache")?.cast_into::<PyDict>().map(Bound::unbind).map_err(PyErr::from)
        }) {
            let _ = cache.bind(py).set_item(&filename, (source.len(), py.None(), lines, &filename));
        }
        let globals = PyDict::new(py);
        globals.set_item(pyo3::intern!(py, "__name__"), pyo3::intern!(py, "rafcon_script"))?;
        let builtins = BUILTINS.get_or_try_init(py, || py.import("builtins").map(Bound::unbind))?;
        globals.set_item(pyo3::intern!(py, "__builtins__"), builtins.bind(py))?;
        let definitions_only = py
            .import("rafcon_rs._scripts")
            .and_then(|m| m.getattr("definitions_only")?.call1((&**source,))?.is_truthy())
            .unwrap_or(false);
        let c = Arc::new(Compiled {
            code: code.unbind(),
            filename,
            globals: globals.unbind(),
            definitions_only,
            reusable: Mutex::new(None),
        });
        self.compiled.lock().unwrap_or_else(PoisonError::into_inner).insert(source.clone(), c.clone());
        Ok(c)
    }

    /// A fresh module with the script's definitions (the module of one run).
    fn module<'py>(
        &self,
        py: Python<'py>,
        call: &ScriptCall<'_>,
        source: &Arc<str>,
    ) -> PyResult<(Bound<'py, PyDict>, Arc<Compiled>)> {
        let compiled = self.compile(py, source, || call.script_file(), call.state)?;
        let keep = !call.context.recompile_scripts();
        let key = (call.context.machine_run(), call.path.clone());
        if keep && let Some(d) = self.kept.lock().unwrap_or_else(PoisonError::into_inner).modules.get(&key) {
            return Ok((d.bind(py).clone(), compiled.clone()));
        }
        if compiled.definitions_only
            && let Some(d) = compiled.reusable.lock().unwrap_or_else(PoisonError::into_inner).as_ref()
        {
            return Ok((d.bind(py).clone(), compiled.clone()));
        }
        // The globals of a fresh module (RAFCON makes a module object; a dict is what its code sees).
        let dict = compiled.globals.bind(py).copy()?;
        match call.script_file().and_then(Path::to_str) {
            Some(f) => dict.set_item(pyo3::intern!(py, "__file__"), f)?,
            None => dict.set_item(pyo3::intern!(py, "__file__"), &compiled.filename)?,
        }
        // SAFETY: code and dict are live objects owned by this thread while the GIL is held; the result is
        // a new reference (or NULL with an exception set), taken over by `from_owned_ptr_or_err`.
        let r = unsafe {
            let res = ffi::PyEval_EvalCode(compiled.code.as_ptr(), dict.as_ptr(), dict.as_ptr());
            Bound::from_owned_ptr_or_err(py, res)
        };
        r?;
        if compiled.definitions_only {
            *compiled.reusable.lock().unwrap_or_else(PoisonError::into_inner) = Some(dict.clone().unbind());
        }
        if keep {
            let mut kept = self.kept.lock().unwrap_or_else(PoisonError::into_inner);
            if !kept.runs.contains(&key.0) {
                kept.runs.push_back(key.0);
                if kept.runs.len() > KEPT_RUNS
                    && let Some(old) = kept.runs.pop_front()
                {
                    kept.modules.retain(|(run, _), _| *run != old);
                }
            }
            kept.modules.insert(key, dict.clone().unbind());
        }
        Ok((dict, compiled))
    }

    fn script_error(&self, py: Python<'_>, e: &PyErr, compiled_as: Option<&str>, file: Option<&Path>) -> ScriptError {
        let value = e.value(py);
        let message =
            format!("{}: {}", type_name(&value.get_type()), value.str().map(|s| s.to_string()).unwrap_or_default());
        let tb = cached(&FORMAT_EXCEPTION, py, "traceback", "format_exception")
            .and_then(|f| f.call1((value.get_type(), value, e.traceback(py))))
            .and_then(|lines| lines.extract::<Vec<String>>())
            .map(|lines| lines.concat())
            .ok();
        // The same text may have been compiled for another state: name this state's file.
        let tb = match (tb, compiled_as, file) {
            (Some(t), Some(c), Some(f)) => {
                Some(t.replace(&format!("File \"{c}\""), &format!("File \"{}\"", f.display())))
            }
            (t, _, _) => t,
        };
        ScriptError { message, traceback: tb.map(|t| t.trim_end().to_string()), value: from_py(value.as_any()) }
    }

    /// Calls `function` of the script (`execute` or `backward_execute`); `Ok(None)` if the script does not
    /// define it.
    fn call_function(
        &self,
        py: Python<'_>,
        call: &mut ScriptCall<'_>,
        source: &Arc<str>,
        function: &str,
    ) -> Result<Option<Value>, ScriptError> {
        let (module, compiled) = match self.module(py, call, source) {
            Ok(m) => m,
            Err(e) => return Err(self.script_error(py, &e, None, call.script_file())),
        };
        let Ok(Some(f)) = module.get_item(function) else { return Ok(None) };
        let state = call.state;
        let inputs = PyDict::new(py);
        let outputs = PyDict::new(py);
        let fill = || -> PyResult<()> {
            for (id, v) in &call.inputs.ports {
                if let Some(p) = state.input_data_ports.get(id) {
                    inputs.set_item(self.name(py, &p.name), to_py(py, v, true)?)?;
                }
            }
            if let Some(e) = &call.inputs.error {
                inputs.set_item("error", to_py(py, e, true)?)?;
            }
            for (id, v) in &call.outputs.ports {
                if let Some(p) = state.output_data_ports.get(id) {
                    outputs.set_item(self.name(py, &p.name), to_py(py, v, false)?)?;
                }
            }
            Ok(())
        };
        if let Err(e) = fill() {
            return Err(self.script_error(py, &e, None, call.script_file()));
        }
        // RAFCON compat (spec 4.2): an empty dict is replaced by a fresh one (RAFCON's `if not outputs:
        // outputs = {}`): what a state without output ports writes goes nowhere; `self.output_data` and
        // `self.input_data` stay the state's own.
        let outputs_arg = if outputs.is_empty() { PyDict::new(py) } else { outputs.clone() };
        let inputs_arg = if inputs.is_empty() { PyDict::new(py) } else { inputs.clone() };
        let gvm = match self.gvm_proxy(py, call.context.gvm()) {
            Ok(g) => g,
            Err(e) => return Err(self.script_error(py, &e, None, call.script_file())),
        };
        let running = Running::new(
            call.context.clone(),
            inputs.clone().unbind(),
            outputs.clone().unbind(),
            self.persistent.clone(),
        );
        let me = match running_self(py, running) {
            Ok(me) => me,
            Err(e) => return Err(self.script_error(py, &e, None, call.script_file())),
        };
        let args = (me.object().clone(), inputs_arg, outputs_arg, gvm);

        // Escalation: the engine may ask to raise PreemptedError in this thread while the script runs.
        // SAFETY: reads the current thread's identifier; no preconditions.
        let tid = unsafe { ffi::PyThread_get_thread_ident() } as std::os::raw::c_long;
        call.context.script_started(tid as u64);
        crate::interrupt::script_started(tid as u64);
        let result = f.call1(args);
        // Still holding the GIL: no interrupt can be raised any more, and a pending one is withdrawn.
        crate::interrupt::script_finished(tid as u64);
        if call.context.script_finished() {
            // SAFETY: the GIL is held; NULL clears a pending asynchronous exception of this thread.
            unsafe { ffi::PyThreadState_SetAsyncExc(tid, std::ptr::null_mut()) };
        }
        recycle(me);
        for (k, v) in outputs.iter() {
            let key = k.cast::<PyString>().ok();
            match key.as_ref().and_then(|n| py_str(n)) {
                Some(name) => call.set_output(&name, from_py(&v)),
                None => call.unknown_outputs.push((k.repr().map(|r| r.to_string()).unwrap_or_default(), from_py(&v))),
            }
        }
        if crate::init::library_mode() {
            // RAFCON compat (spec 4.2): the state keeps the dicts its script ran with (`input_data`,
            // `output_data`, undeclared keys included; `error` added when the script raised).
            if let Err(e) = &result
                && !e.is_instance_of::<PreemptedError>(py)
            {
                let _ = outputs.set_item("error", e.value(py));
            }
            let dicts = crate::view::ScriptDicts { inputs: inputs.clone().unbind(), outputs: outputs.clone().unbind() };
            crate::view::keep_script_dicts(call.inputs, dicts);
        }

        match result {
            Ok(r) => {
                let v = from_py(&r);
                if let Value::Opaque(_) = v {
                    // RAFCON compat (spec 4.3): looking up an unhashable value among the outcome ids fails
                    // like an exception escaping `execute` (unless the state was preempted: that comes first).
                    if let Err(e) = r.hash()
                        && !call.context.preempted()
                    {
                        if crate::init::library_mode() {
                            let _ = outputs.set_item("error", e.value(py));
                        }
                        return Err(self.script_error(py, &e, None, call.script_file()));
                    }
                    // An object: match it with Python equality (a numpy integer equals an outcome id).
                    for o in state.outcomes.values() {
                        if r.eq(o.id.0).unwrap_or(false) {
                            return Ok(Some(Value::Int(o.id.0)));
                        }
                    }
                    for o in state.outcomes.values() {
                        if r.eq(&o.name).unwrap_or(false) {
                            return Ok(Some(Value::Str(o.name.clone())));
                        }
                    }
                }
                Ok(Some(v))
            }
            Err(e) if e.is_instance_of::<PreemptedError>(py) => Ok(Some(Value::None)),
            Err(e) => Err(self.script_error(py, &e, Some(&compiled.filename), call.script_file())),
        }
    }

    /// A port name as a Python string, made once per name.
    fn name<'py>(&self, py: Python<'py>, name: &str) -> Bound<'py, PyString> {
        let mut names = self.names.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(n) = names.get(name) {
            return n.bind(py).clone();
        }
        let n = PyString::intern(py, name);
        if names.len() < 100_000 {
            names.insert(name.to_string(), n.clone().unbind());
        }
        n
    }

    /// The `gvm` object for a manager, made once per manager.
    fn gvm_proxy(&self, py: Python<'_>, gvm: &Arc<GlobalVariableManager>) -> PyResult<Py<GvmProxy>> {
        let mut cache = self.gvm_proxies.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, p)) = cache.iter().find(|(g, _)| Arc::ptr_eq(g, gvm)) {
            return Ok(p.clone_ref(py));
        }
        let p = Py::new(py, GvmProxy { gvm: Some(gvm.clone()) })?;
        cache.push((gvm.clone(), p.clone_ref(py)));
        Ok(p)
    }

    /// RAFCON compat (spec 4.1): a state without `script.py` fails when it runs, with the `TypeError` of
    /// compiling no text.
    fn missing_script(&self, py: Python<'_>, call: &ScriptCall<'_>) -> ScriptError {
        let msg = format!("state {:?} ({}) has no script.py", call.state.name, call.path);
        let e = pyo3::exceptions::PyTypeError::new_err(msg.clone());
        ScriptError { message: format!("TypeError: {msg}"), traceback: None, value: from_py(e.value(py).as_any()) }
    }
}

impl ScriptHost for PythonHost {
    fn name(&self) -> &str {
        "python"
    }

    fn execute(&self, call: &mut ScriptCall<'_>) -> ScriptOutcome {
        keep_thread_state();
        Python::attach(|py| {
            let _current = proxy::enter(call.context);
            let Some(source) = call.state.script().cloned() else {
                return ScriptOutcome::Failed(self.missing_script(py, call));
            };
            match self.call_function(py, call, &source, "execute") {
                Ok(Some(Value::Opaque(o))) => ScriptOutcome::Unknown(o.0.repr()),
                Ok(Some(v)) => ScriptOutcome::Returned(v),
                Ok(None) => {
                    let e = pyo3::exceptions::PyAttributeError::new_err("the script defines no function 'execute'");
                    ScriptOutcome::Failed(self.script_error(py, &e, None, call.script_file()))
                }
                Err(e) => ScriptOutcome::Failed(e),
            }
        })
    }

    fn backward_execute(&self, call: &mut ScriptCall<'_>) -> Result<(), ScriptError> {
        keep_thread_state();
        Python::attach(|py| {
            let _current = proxy::enter(call.context);
            let Some(source) = call.state.script().cloned() else { return Ok(()) };
            self.call_function(py, call, &source, "backward_execute").map(|_| ())
        })
    }

    fn has_backward(&self, state: &State) -> bool {
        state.script().is_some_and(|s| s.contains("def backward_execute"))
    }

    fn interrupt(&self, context: &rafcon_engine::ScriptContext) -> bool {
        Python::attach(|py| match context.claim_interrupt() {
            Some(tid) => {
                // The script of this state still runs on `tid`: it marks its end while holding the GIL.
                crate::interrupt::interrupt(py, tid);
                true
            }
            None => false,
        })
    }

    fn make_error(&self, message: &str) -> Value {
        Python::attach(|py| from_py(pyo3::exceptions::PyRuntimeError::new_err(message.to_string()).value(py).as_any()))
    }

    fn make_exception(&self, class: &str, argument: &str) -> Value {
        Python::attach(|py| {
            let made = py.import("builtins").and_then(|b| b.getattr(class)).and_then(|c| c.call1((argument,)));
            match made {
                Ok(e) => from_py(&e),
                Err(_) => self.make_error(&format!("{class}: {argument}")),
            }
        })
    }

    fn prepare(&self, state: &State, script_file: Option<&Path>) -> Result<(), ScriptError> {
        let Some(source) = state.script().cloned() else { return Ok(()) };
        Python::attach(|py| match self.compile(py, &source, || script_file, state) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.script_error(py, &e, None, script_file)),
        })
    }
}

/// Why a script does not compile (Python's `SyntaxError`, with its place).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompileError {
    /// `SyntaxError: invalid syntax`.
    pub message: String,
    pub line: u32,
    pub column: u32,
}

/// Compiles `source` as RAFCON does when the state runs (`rafcon validate`), after `start`: `None` if it
/// compiles.
pub(crate) fn compile_error_after(
    start: fn() -> Result<(), InitError>,
    source: &str,
    filename: &str,
) -> Result<Option<CompileError>, InitError> {
    start()?;
    Python::attach(|py| -> PyResult<Option<CompileError>> {
        let r = py.import("rafcon_rs._scripts")?.getattr("compile_error")?.call1((source, filename))?;
        let found: Option<(String, u32, u32)> = r.extract()?;
        Ok(found.map(|(message, line, column)| CompileError { message, line, column }))
    })
    .map_err(|e| InitError::Setup(e.to_string()))
}

/// Every script of the machine (library contents included) that does not compile, as an error; one
/// warning if Python cannot be started (by `start`).
pub(crate) fn script_diagnostics_after(
    start: fn() -> Result<(), InitError>,
    sm: &StateMachine,
    folders: &HashMap<StatePath, PathBuf>,
) -> Vec<Diagnostic> {
    let mut scripts = Vec::new();
    collect_scripts(&sm.root, StatePath::root(sm.root.id.clone()), &mut scripts);
    let mut out = Vec::new();
    // The same text compiles the same: chains of thousands of states share a few scripts.
    let mut known: HashMap<Arc<str>, Option<CompileError>> = HashMap::new();
    for (path, source) in scripts {
        let file = folders.get(&path).map(|f| f.join("script.py"));
        let result = match known.get(&source) {
            Some(r) => r.clone(),
            None => {
                let name = file.as_ref().map_or_else(|| format!("<script of {path}>"), |f| f.display().to_string());
                match compile_error_after(start, &source, &name) {
                    Ok(r) => {
                        known.insert(source.clone(), r.clone());
                        r
                    }
                    Err(e) => {
                        out.push(Diagnostic::warning(
                            "python-unavailable",
                            format!("the scripts were not compiled: {e}"),
                        ));
                        return out;
                    }
                }
            }
        };
        if let Some(e) = result {
            let state =
                sm.state(&path).map(|s| format!("{} ({:?})", s.id, s.name)).unwrap_or_else(|_| path.to_string());
            let mut d = Diagnostic::error(
                "script-syntax-error",
                format!(
                    "script.py of state {state} does not compile: {} (line {}, column {})",
                    e.message, e.line, e.column
                ),
            )
            .at(&path)
            .on(Element::Script);
            d.state_names = Some(sm.names_of(&path));
            if let Some(f) = file {
                d = d.in_file(f);
            }
            out.push(d);
        }
    }
    out
}

fn collect_scripts(state: &State, path: StatePath, out: &mut Vec<(StatePath, Arc<str>)>) {
    if let Some(s) = state.script() {
        out.push((path.clone(), s.clone()));
    }
    for child in state.children() {
        collect_scripts(child, path.child(&child.id), out);
    }
    if let Some(content) = state.library().and_then(|l| l.content.as_ref()) {
        collect_scripts(content, path.child(&content.id), out);
    }
}
