//! RAFCON's state objects (spec 4.4): `StateCore`, the Rust base of the Python class
//! `rafcon.core.states.state.State` (python/rafcon_rs/_rafcon/core/states/), and how its objects are made.
//! One class tree for every use: `self` of a running script, the other states of its machine
//! (`self.parent`, `get_previously_executed_state()`, children), and the states of machines a program
//! builds, loads, edits and runs (`ExecutionState("name")`, `rafcon_rs.load(...)`). Which one an object is,
//! its [`Binding`] says.
//!
//! The methods here are the primitives; the RAFCON API (argument handling, RAFCON's exception classes) is
//! the Python classes' business.

use crate::convert::{from_py, plain_value, resolve_type, to_py, type_name};
use crate::doc::{Doc, Loc, LocRef, lock_loc, rebase_path};
use crate::errors::{edit_error, value_error};
use crate::proxy::{self, Persistent};
use crate::scoped::OrderedScoped;
use pyo3::exceptions::{PyAttributeError, PyNotImplementedError, PyRuntimeError, PyTypeError};
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyString, PyTuple, PyType};
use pyo3::{PyTraverseError, PyVisit};
use rafcon_engine::{PortValues, ScriptContext, StateRef};
use rafcon_model::{
    DataFlowId, DataPortId, DataType, Edit, EditError, IdCounters, IdMap, Outcome, OutcomeId, PortKind, State, StateId,
    StateKind, StateMachine, StatePath, StateType, TransitionId, Value,
};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

/// What a state object stands for.
#[derive(Default)]
enum Binding {
    /// Made by `__new__`, before a constructor (`__init__`) or the script host filled it.
    #[default]
    Empty,
    /// `self` of a running script.
    Running(Running),
    /// Another state of a running machine, as a script reached it.
    Live(Live),
    /// A state of a machine held for Python (built, loaded or edited by a program, or made by a script).
    Model(LocRef),
}

/// `self` of a running script: the engine's context of this run, the dicts it was given.
pub struct Running {
    pub ctx: ScriptContext,
    pub inputs: Py<PyDict>,
    /// `self.output_data`: the `outputs` argument, unless the state has no output ports (spec 4.2).
    pub outputs: Py<PyDict>,
    pub persistent: Persistent,
    logger: OnceLock<Py<PyAny>>,
    /// `self.parent`, made at the first access.
    parent: OnceLock<Py<PyAny>>,
}

impl Running {
    pub fn new(ctx: ScriptContext, inputs: Py<PyDict>, outputs: Py<PyDict>, persistent: Persistent) -> Running {
        Running { ctx, inputs, outputs, persistent, logger: OnceLock::new(), parent: OnceLock::new() }
    }
}

/// Another state of the running machine: what the engine knows of it, and the asking script's context
/// (to read the machine as it is now and to change it).
struct Live {
    ctx: ScriptContext,
    r: StateRef,
}

/// The Rust base of RAFCON's state classes. Its `__dict__` (for attributes scripts set on `self`) and weak
/// reference slots are made only when used: a `self` is made for every run.
#[pyclass(subclass, dict, weakref, module = "rafcon_rs._native", name = "StateCore")]
pub struct StateCore {
    bind: Binding,
}

/// The Python classes the engine makes objects of (python/rafcon_rs/_objects.py).
struct Classes {
    states: Vec<(StateType, Py<PyType>)>,
    /// Where the attribute dict and the weak reference list sit in objects of the classes whose `self`
    /// objects are reused (execution and decider states, [`spare_slot`]): `__dictoffset__` and
    /// `__weakrefoffset__` of the class (read as attributes: the type struct is opaque in the stable ABI).
    spare_offsets: [(isize, isize); 2],
    outcome: Py<PyAny>,
    input_port: Py<PyAny>,
    output_port: Py<PyAny>,
    scoped_variable: Py<PyAny>,
    scoped_data: Py<PyAny>,
    transition: Py<PyAny>,
    data_flow: Py<PyAny>,
    state_machine: Py<PyAny>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let m = py.import("rafcon_rs._objects")?;
        let table = m.getattr("STATE_CLASSES")?;
        let mut states = Vec::new();
        let core = py.get_type::<StateCore>();
        for t in StateType::ALL {
            let cls = table.get_item(t.class_name())?.cast_into::<PyType>()?;
            if !cls.is_subclass(&core)? {
                return Err(PyTypeError::new_err(format!("{} is no subclass of StateCore", t.class_name())));
            }
            states.push((t, cls.unbind()));
        }
        let mut spare_offsets = [(0, 0); 2];
        for (t, cls) in &states {
            if let Some(i) = spare_slot(*t) {
                let cls = cls.bind(py);
                spare_offsets[i] =
                    (cls.getattr("__dictoffset__")?.extract()?, cls.getattr("__weakrefoffset__")?.extract()?);
            }
        }
        let get = |name: &str| m.getattr(name).map(Bound::unbind);
        Ok(Classes {
            states,
            spare_offsets,
            outcome: get("Outcome")?,
            input_port: get("InputDataPort")?,
            output_port: get("OutputDataPort")?,
            scoped_variable: get("ScopedVariable")?,
            scoped_data: get("ScopedData")?,
            transition: get("Transition")?,
            data_flow: get("DataFlow")?,
            state_machine: get("StateMachine")?,
        })
    })
}

/// RAFCON's process-wide id counters as Python holds them: (transition, data flow).
type Counters = (u64, u64);

/// RAFCON's scoped data of `container` as a dict: `str(port id) + state id` → `ScopedData(name, value,
/// value_type, from_state, data_port_type)`. RAFCON compat: entries of the container's own ports (inputs and
/// scoped variables) have the port type `ScopedVariable`, outputs of children `OutputDataPort`; a
/// default's value type is its variable's type, any other the value's.
pub(crate) fn scoped_data_dict<'py>(
    py: Python<'py>,
    container: &State,
    table: &OrderedScoped,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let cls = classes(py)?;
    for ((owner, port), entry, default) in table.entries() {
        let (name, port_cls, declared) = if *owner == container.id {
            match container.port(*port) {
                Some((_, p)) => (p.name.as_str(), &cls.scoped_variable, Some(&p.data_type)),
                None => continue,
            }
        } else {
            match container.child(owner).and_then(|c| c.output_data_ports.get(port)) {
                Some(p) => (p.name.as_str(), &cls.output_port, None),
                None => continue,
            }
        };
        let value = to_py(py, &entry.value, false)?;
        let value_type = match declared.filter(|_| default).and_then(|t| resolve_type(py, t)) {
            Some(t) => t,
            None => value.get_type().into_any(),
        };
        let item =
            cls.scoped_data.bind(py).call1((name, value, value_type, entry.writer.as_str(), port_cls.bind(py)))?;
        d.set_item(format!("{}{}", port.0, owner.as_str()), item)?;
    }
    Ok(d)
}

/// A new object of `cls` (a subclass of `StateCore`) holding `bind`, made by `StateCore`'s own `tp_new`
/// without calling the class's `__new__` or `__init__` (a script's `self` is not a state it constructs).
fn new_state_object<'py>(py: Python<'py>, state_type: StateType, bind: Binding) -> PyResult<Bound<'py, StateCore>> {
    let c = classes(py)?;
    let cls = c
        .states
        .iter()
        .find(|(t, _)| *t == state_type)
        .map(|(_, c)| c.bind(py))
        .ok_or_else(|| PyRuntimeError::new_err(format!("no Python class for {}", state_type.class_name())))?;
    let args = PyTuple::empty(py);
    // SAFETY: StateCore's `tp_new` takes (subtype, args, kwargs) for any subtype of StateCore (`cls` is one,
    // checked when the classes were loaded) and returns a new reference or NULL with an exception set.
    let obj = unsafe {
        let core = py.get_type::<StateCore>();
        // The slot is read through the stable ABI's accessor (StateCore is a heap type).
        let slot = ffi::PyType_GetSlot(core.as_type_ptr(), ffi::Py_tp_new);
        if slot.is_null() {
            return Err(PyTypeError::new_err("StateCore without tp_new"));
        }
        let new: ffi::newfunc = std::mem::transmute(slot);
        Bound::from_owned_ptr_or_err(py, new(cls.as_type_ptr(), args.as_ptr(), std::ptr::null_mut()))?
    };
    let obj = obj.cast_into::<StateCore>()?;
    obj.borrow_mut().bind = bind;
    Ok(obj)
}

thread_local! {
    /// The `self` of the last run on this thread that nothing else refers to, by class (execution state,
    /// decider): the next run of such a state on this thread gets it instead of a new object.
    static SPARE: std::cell::RefCell<[Option<Py<StateCore>>; 2]> = const { std::cell::RefCell::new([None, None]) };
}

fn spare_slot(t: StateType) -> Option<usize> {
    match t {
        StateType::Execution => Some(0),
        StateType::Decider => Some(1),
        _ => None,
    }
}

/// `self` of one run of a script, made by [`running_self`]; [`recycle`] takes it back after the run.
pub struct RunningSelf<'py> {
    obj: Bound<'py, StateCore>,
    slot: Option<usize>,
}

impl<'py> RunningSelf<'py> {
    pub fn object(&self) -> &Bound<'py, StateCore> {
        &self.obj
    }
}

/// `self` of a running script, an instance of its RAFCON class (`ExecutionState`, `DeciderState`).
pub fn running_self<'py>(py: Python<'py>, running: Running) -> PyResult<RunningSelf<'py>> {
    let t = running.ctx.state().state_type();
    let slot = spare_slot(t);
    if let Some(i) = slot
        && let Some(obj) = SPARE.with(|s| s.borrow_mut()[i].take())
    {
        let obj = obj.into_bound(py);
        obj.borrow_mut().bind = Binding::Running(running);
        return Ok(RunningSelf { obj, slot });
    }
    let obj = new_state_object(py, t, Binding::Running(running))?;
    Ok(RunningSelf { obj, slot })
}

/// After a run: keeps `me` for the next run on this thread if nothing refers to it any more — no
/// reference besides `me`, no attribute set, no weak reference — so that no script can tell it from a new
/// object. Making and freeing a Python object costs more than a small script.
pub fn recycle(me: RunningSelf<'_>) {
    let Some(i) = me.slot else { return };
    let Ok(c) = classes(me.obj.py()) else { return };
    let (dict_offset, weak_offset) = c.spare_offsets[i];
    let ptr = me.obj.as_ptr();
    // SAFETY: `ptr` is a live object (held by `me`) of the class of slot `i` (running_self made it), whose
    // `dict` and `weakref` slots are at the class's (positive) `__dictoffset__` / `__weakrefoffset__` (the
    // dict, if there is one, is a dict); reading them and the reference count needs the interpreter lock,
    // which `me` proves.
    let unobserved = unsafe {
        let slot = |offset: isize| (offset > 0).then(|| *ptr.cast::<u8>().offset(offset).cast::<*mut ffi::PyObject>());
        let no_attributes = slot(dict_offset).is_some_and(|d| d.is_null() || ffi::PyDict_Size(d) == 0);
        let no_weak_references = slot(weak_offset).is_some_and(|w| w.is_null());
        ffi::Py_REFCNT(ptr) == 1 && no_attributes && no_weak_references
    };
    if !unobserved {
        return;
    }
    // The run's objects go now, as they would with the object.
    let old = std::mem::take(&mut me.obj.borrow_mut().bind);
    drop(old);
    SPARE.with(|s| {
        if let Ok(mut s) = s.try_borrow_mut()
            && s[i].is_none()
        {
            s[i] = Some(me.obj.unbind());
        }
    });
}

fn live_object<'py>(py: Python<'py>, ctx: &ScriptContext, r: StateRef) -> PyResult<Bound<'py, PyAny>> {
    let t = r.state.state_type();
    Ok(new_state_object(py, t, Binding::Live(Live { ctx: ctx.clone(), r }))?.into_any())
}

/// The object of the state at `path` in `doc`: the registered one, or a new one registered now.
pub fn model_object<'py>(py: Python<'py>, doc: &Py<Doc>, path: &StatePath) -> PyResult<Bound<'py, StateCore>> {
    let state_type = {
        let d = doc.get().lock();
        if let Some(o) = d.object_at(py, path) {
            return Ok(o.into_bound(py).cast_into::<StateCore>()?);
        }
        d.sm.state(path).map_err(|e| value_error(e.to_string()))?.state_type()
    };
    let loc: LocRef = Arc::new(Mutex::new(Loc { doc: doc.clone_ref(py), path: path.clone() }));
    let obj = new_state_object(py, state_type, Binding::Model(loc.clone()))?;
    doc.get().lock().register(path.clone(), obj.clone().into_any().unbind(), loc);
    Ok(obj)
}

/// The objects of a doc's registry that moved: rebinds each to `doc` at its new path and registers it.
fn rebind_all(py: Python<'_>, doc: &Py<Doc>, moved: Vec<(StatePath, Py<PyAny>, LocRef)>) {
    let mut d = doc.get().lock();
    for (path, obj, loc) in moved {
        {
            let mut l = lock_loc(&loc);
            l.doc = doc.clone_ref(py);
            l.path = path.clone();
        }
        d.register(path, obj, loc);
    }
}

/// An `Outcome` object (`outcome_id`, `name`) of `owner` (a state object or `None`).
pub fn outcome_object<'py>(
    py: Python<'py>,
    o: &Outcome,
    owner: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let owner = owner.cloned().unwrap_or_else(|| py.None().into_bound(py));
    classes(py)?.outcome.bind(py).call_method1("_of", (owner, o.id.0, o.name.as_str()))
}

fn port_object<'py>(
    py: Python<'py>,
    cls: &Py<PyAny>,
    p: &rafcon_model::DataPort,
    owner: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let t = resolve_type(py, &p.data_type).unwrap_or_else(|| PyString::new(py, p.data_type.name()).into_any());
    cls.bind(py).call_method1("_of", (owner, p.id.0, p.name.as_str(), t, to_py(py, &p.default_value, false)?))
}

fn ports_dict<'py>(
    py: Python<'py>,
    cls: &Py<PyAny>,
    ports: &IdMap<DataPortId, rafcon_model::DataPort>,
    owner: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in ports.values() {
        d.set_item(p.id.0, port_object(py, cls, p, owner)?)?;
    }
    Ok(d)
}

/// Values by port name (inputs or outputs of `state`, `error` included).
fn values_dict<'py>(py: Python<'py>, named: Vec<(String, Value)>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in named {
        d.set_item(k, to_py(py, &v, false)?)?;
    }
    Ok(d)
}

fn secs(t: Option<f64>) -> Option<Duration> {
    t.map(|t| Duration::from_secs_f64(if t.is_finite() { t.max(0.0) } else { 1e9 }))
}

/// RAFCON's logger name of a state: `rafcon.<name>` (the name itself if it starts with `rafcon.`).
fn logger_name(state_name: &str) -> String {
    if state_name.starts_with("rafcon.") { state_name.to_string() } else { format!("rafcon.{state_name}") }
}

fn running_machine_only(what: &str) -> PyErr {
    PyNotImplementedError::new_err(format!(
        "{what}: states of the running machine change through their container's add_*/remove_* methods in \
         rafcon-rs (self.parent and the containers reached from it)"
    ))
}

/// A port type given as a Python type or a name (`None`: `object`).
pub fn data_type_of(t: Option<&Bound<'_, PyAny>>) -> PyResult<DataType> {
    match t {
        None => Ok(DataType::new("object")),
        Some(t) if t.is_none() => Ok(DataType::new("object")),
        Some(t) => match t.cast::<PyType>() {
            Ok(t) => Ok(DataType::new(&type_name(t))),
            Err(_) => Ok(DataType::new(&t.str()?.to_string())),
        },
    }
}

/// A Python value as the model keeps it: plain data as itself, anything else as an opaque object.
pub fn model_value(v: &Bound<'_, PyAny>) -> Value {
    plain_value(v, 0).unwrap_or_else(|| from_py(v))
}

fn port_kind(kind: &str) -> PyResult<PortKind> {
    match kind {
        "input" => Ok(PortKind::Input),
        "output" => Ok(PortKind::Output),
        "scoped" => Ok(PortKind::Scoped),
        other => Err(value_error(format!("unknown port kind {other:?}"))),
    }
}

impl StateCore {
    /// The state as the model has it now.
    fn model(&self) -> PyResult<Arc<State>> {
        match &self.bind {
            Binding::Running(r) => Ok(r.ctx.state().clone()),
            Binding::Live(l) => Ok(l.r.state.clone()),
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let d = doc.get().lock();
                d.sm.state(&path).cloned().map_err(|_| gone(&path))
            }
            Binding::Empty => Err(PyRuntimeError::new_err(
                "this state object was not initialised: call its class's __init__ (e.g. ExecutionState(\"name\"))",
            )),
        }
    }

    /// The doc and path of a state of a held machine.
    fn place(&self) -> Option<(Py<Doc>, StatePath)> {
        match &self.bind {
            Binding::Model(loc) => Some(placed(loc)),
            _ => None,
        }
    }

    fn ctx(&self) -> Option<&ScriptContext> {
        match &self.bind {
            Binding::Running(r) => Some(&r.ctx),
            Binding::Live(l) => Some(&l.ctx),
            _ => None,
        }
    }

    /// Where the state is in the running machine.
    fn path(&self) -> Option<&StatePath> {
        match &self.bind {
            Binding::Running(r) => Some(r.ctx.path()),
            Binding::Live(l) => Some(&l.r.path),
            _ => None,
        }
    }

    /// Applies an edit to the state's machine: a held machine's doc, or the running machine (a live edit,
    /// the interpreter lock released meanwhile). `make` gets the state's path.
    fn edit(&self, py: Python<'_>, what: &str, make: impl FnOnce(&StatePath) -> Edit) -> PyResult<Edit> {
        match &self.bind {
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let (result, run) = {
                    let mut d = doc.get().lock();
                    (d.edit(make(&path)), d.run.clone())
                };
                let edit = result.map(|a| a.edit).map_err(|e| edit_error(py, e))?;
                // RAFCON compat: a program editing a machine while it runs edits what runs (one model in
                // RAFCON): a container waiting for a start state or a transition goes on with it.
                if let Some(view) = run.filter(|v| v.engine.mode().is_running()) {
                    let live = edit.clone();
                    let _ = py.detach(move || view.engine.apply_edit(live));
                }
                Ok(edit)
            }
            Binding::Live(l) => {
                let edit = make(&l.r.path);
                let ctx = l.ctx.clone();
                let applied = py.detach(move || ctx.edit_machine(edit)).map_err(value_error)?;
                Ok(applied.edit)
            }
            Binding::Running(_) => Err(running_machine_only(what)),
            Binding::Empty => Err(PyRuntimeError::new_err(format!("{what}: the state object was not initialised"))),
        }
    }

    /// The container as it is now (edits included).
    fn current(&self, what: &str) -> PyResult<Arc<State>> {
        match &self.bind {
            Binding::Live(l) => l
                .ctx
                .state_at(&l.r.path)
                .ok_or_else(|| value_error(format!("{what}: state {} is no longer in the machine", l.r.path))),
            _ => self.model(),
        }
    }

    /// The machine object (`StateMachine`) of a running machine whose root is `root`.
    fn machine_object<'py>(&self, py: Python<'py>, root: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let ctx = self.ctx().ok_or_else(|| PyRuntimeError::new_err("not part of a running machine"))?;
        let root_path = StatePath::root(ctx.path().ids()[0].clone());
        let folder = ctx.state_folder(&root_path).map(|p| p.display().to_string());
        classes(py)?.state_machine.bind(py).call_method1("_running", (root, folder, ctx.machine_run()))
    }

    /// The object of the running machine's root state (`slf` itself if it is the root).
    fn root_object<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let this = slf.borrow();
        let (Some(ctx), Some(path)) = (this.ctx(), this.path()) else {
            return Err(PyRuntimeError::new_err("not part of a running machine"));
        };
        if path.len() == 1 {
            return Ok(slf.clone().into_any());
        }
        let root_path = StatePath::root(path.ids()[0].clone());
        let r = ctx.state_ref(&root_path).ok_or_else(|| PyRuntimeError::new_err("the machine has no root"))?;
        live_object(py, ctx, r)
    }

    fn flag(&self, which: Flag) -> bool {
        match &self.bind {
            Binding::Running(r) => match which {
                Flag::Preempted => r.ctx.preempted(),
                Flag::Paused => r.ctx.paused(),
                Flag::Started => r.ctx.started(),
            },
            Binding::Live(l) => match which {
                Flag::Preempted => l.r.preempted(),
                Flag::Paused => l.r.paused(),
                Flag::Started => l.r.started(),
            },
            _ => false,
        }
    }

    fn wait(&self, py: Python<'_>, on: Wait, timeout: Option<f64>) -> bool {
        let t = secs(timeout);
        match &self.bind {
            Binding::Running(r) => {
                let ctx = r.ctx.clone();
                py.detach(move || match on {
                    Wait::Preemption => ctx.preemptive_wait(t),
                    Wait::Interruption => ctx.wait_for_interruption(t),
                    Wait::Unpause => ctx.wait_for_unpause(t),
                })
            }
            Binding::Live(l) => {
                let r = l.r.clone();
                py.detach(move || match on {
                    Wait::Preemption => r.preemptive_wait(t),
                    Wait::Interruption => r.wait_for_interruption(t),
                    Wait::Unpause => r.wait_for_unpause(t),
                })
            }
            // A state that does not run is never preempted: the wait lasts its time.
            _ => {
                if let Some(t) = t {
                    py.detach(|| std::thread::sleep(t.min(Duration::from_secs(86_400))));
                }
                false
            }
        }
    }

    fn event(&self, flag: EventKind) -> StateEvent {
        let source = match &self.bind {
            Binding::Running(r) => EventSource::Running(r.ctx.clone()),
            Binding::Live(l) => EventSource::Live(l.r.clone()),
            _ => EventSource::Nothing,
        };
        StateEvent { source, kind: flag }
    }

    /// The in-memory history of the last run of a held machine, with this state's path.
    fn run_history<R>(&self, f: impl FnOnce(&rafcon_engine::History, &StatePath) -> Option<R>) -> Option<R> {
        let (doc, path) = self.place()?;
        let run = doc.get().lock().run.clone()?;
        let history = run.engine.history()?;
        f(&history, &path)
    }

    /// What the last run of a held machine left on this state.
    fn run_info<R>(&self, f: impl FnOnce(&crate::view::RunInfo, &StatePath) -> Option<R>) -> Option<R> {
        let (doc, path) = self.place()?;
        let run = doc.get().lock().run.clone()?;
        let info = run.info();
        f(&info, &path)
    }

    /// Whether the problems `found` when adding the root of `child_doc` below `parent` are all the child's own
    /// (it had them in its own doc already).
    fn only_its_own(child_doc: &Py<Doc>, parent: &StatePath, found: &[rafcon_model::Diagnostic]) -> bool {
        let d = child_doc.get().lock();
        let mut own = Vec::new();
        rafcon_model::rules::check_tree(&d.sm.root, &parent.child(&d.sm.root.id), &mut own);
        rafcon_model::rules::new_violations(&own, found.to_vec()).is_empty()
    }

    /// A new state (of a doc of its own) from a detached object's state: what `add_state` adds.
    fn state_to_add(spec: &Bound<'_, PyAny>) -> PyResult<(State, Py<Doc>, StatePath)> {
        let core = spec
            .cast::<StateCore>()
            .map_err(|_| PyTypeError::new_err("add_state needs a state made with RAFCON's state classes"))?
            .borrow();
        let Binding::Model(loc) = &core.bind else {
            return Err(value_error(format!(
                "add_state needs a new state (ExecutionState(...), LibraryState(...), ...); {:?} is part of a \
                 running machine already",
                core.model()?.name
            )));
        };
        let (doc, path) = placed(loc);
        let d = doc.get().lock();
        if path.len() != 1 || path != d.root_path() {
            // RAFCON compat: a state that has a parent may be added to another container: RAFCON's object is
            // then in both (its parent the new one); here the new container gets a copy, and the object
            // stands for the copy from then on.
            let state = d.sm.state(&path).map_err(|_| gone(&path))?;
            return Ok((State::clone(state), doc.clone_ref(spec.py()), path));
        }
        Ok((State::clone(&d.sm.root), doc.clone_ref(spec.py()), path))
    }
}

fn placed(loc: &LocRef) -> (Py<Doc>, StatePath) {
    let l = lock_loc(loc);
    // Cloning a Py needs no interpreter lock since PyO3 0.26 when it is held; the callers hold it.
    Python::attach(|py| (l.doc.clone_ref(py), l.path.clone()))
}

fn gone(path: &StatePath) -> PyErr {
    value_error(format!("state {path} is no longer in its state machine (removed, or an edit was undone)"))
}

#[derive(Clone, Copy)]
enum Flag {
    Preempted,
    Paused,
    Started,
}

#[derive(Clone, Copy)]
enum Wait {
    Preemption,
    Interruption,
    Unpause,
}

#[pymethods]
impl StateCore {
    /// An empty object (the Python classes' `__new__` calls it; their `__init__` fills it).
    #[new]
    fn __new__() -> StateCore {
        StateCore { bind: Binding::Empty }
    }

    /// Makes this object a new state of the model type `kind` (the constructors of the state classes): the
    /// root of a machine of its own until it is added to a container. RAFCON's defaults: outcome 0
    /// `success` (with `aborted` and `preempted`), an execution state's default script, a barrier state's
    /// decider.
    /// `script`: the script of an execution or decider state, and of a barrier state's decider.
    #[pyo3(signature = (kind, name, state_id, script = None))]
    fn _new_state(
        slf: &Bound<'_, Self>,
        kind: &str,
        name: String,
        state_id: String,
        script: Option<String>,
    ) -> PyResult<()> {
        let py = slf.py();
        let t = StateType::parse(kind).ok_or_else(|| value_error(format!("unknown state class {kind}")))?;
        let mut state = if t == StateType::Decider { State::new_decider() } else { State::new(t, "") };
        state.id = StateId::new(state_id);
        state.name = name;
        if let Some(text) = script {
            let text: Arc<str> = Arc::from(text.as_str());
            match &mut state.kind {
                StateKind::Execution { script } | StateKind::Decider { script } => *script = Some(text),
                StateKind::BarrierConcurrency(c) => {
                    if let Some(d) = c.states.get_mut(&StateId::decider()) {
                        let d = Arc::make_mut(d);
                        if let StateKind::Decider { script } = &mut d.kind {
                            *script = Some(text);
                        }
                    }
                }
                _ => {}
            }
        }
        let path = StatePath::root(state.id.clone());
        let doc = Doc::new(py, StateMachine::new(state))?;
        let loc: LocRef = Arc::new(Mutex::new(Loc { doc: doc.clone_ref(py), path: path.clone() }));
        slf.borrow_mut().bind = Binding::Model(loc.clone());
        doc.get().lock().register(path, slf.clone().into_any().unbind(), loc);
        Ok(())
    }

    /// The outcomes of a new state: `aborted` and `preempted` plus these (RAFCON's `outcomes=` argument).
    fn _set_outcomes(&self, outcomes: Vec<(i64, String)>) -> PyResult<()> {
        let Some((doc, path)) = self.place() else { return Err(running_machine_only("outcomes")) };
        let mut d = doc.get().lock();
        let s = d.sm.state_mut(&path).map_err(|e| value_error(e.to_string()))?;
        s.outcomes = rafcon_model::reserved_outcomes();
        for (id, name) in outcomes {
            let oid = OutcomeId(id);
            s.outcomes.insert(oid, Outcome { id: oid, name });
        }
        Ok(())
    }

    /// Makes this new state a library state using the library `library_path/library_name`: its content is
    /// read now — in a script from the running machine's library paths, else from the process's (RAFCON's
    /// library manager) — and its outcomes and ports are the library's. `LookupError` (with the reason) if
    /// the library cannot be found or loaded. `version` is the library state's (RAFCON keeps what the
    /// constructor was given, as a string), else the library's; returns the library machine's version.
    #[pyo3(signature = (library_path, library_name, version = None, name = None))]
    fn _set_library(
        &self,
        py: Python<'_>,
        library_path: String,
        library_name: String,
        version: Option<String>,
        name: Option<String>,
    ) -> PyResult<Option<String>> {
        let Some((doc, path)) = self.place() else { return Err(running_machine_only("a library reference")) };
        let (lp, ln) = (library_path.clone(), library_name.clone());
        let found = match proxy::current_context() {
            Some(ctx) => py.detach(move || ctx.library(&lp, &ln)),
            None => py.detach(move || crate::libraries::process_library(&lp, &ln).map_err(|e| e.to_string().into())),
        };
        let (content, lib_version) = found.map_err(|e| pyo3::exceptions::PyLookupError::new_err(e.to_string()))?;
        let mut d = doc.get().lock();
        let old = d.sm.root.clone();
        let mut lib = rafcon_model::LibraryState::new(library_path, library_name);
        lib.version = version.or_else(|| lib_version.clone());
        let mut made = rafcon_model::edit::library_state(name.unwrap_or_else(|| old.name.clone()), lib, content);
        made.id = old.id.clone();
        if path.len() == 1 {
            d.sm.root = Arc::new(made);
        }
        Ok(lib_version)
    }

    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(self.model()?.name.clone())
    }

    /// Renames the state (a checked edit).
    fn _set_name(&self, py: Python<'_>, name: String) -> PyResult<()> {
        self.edit(py, "setting name", |p| Edit::SetName { path: p.clone(), name }).map(|_| ())
    }

    #[getter]
    fn state_id(&self) -> PyResult<String> {
        Ok(self.model()?.id.as_str().to_string())
    }

    /// Gives a state that is the root of its machine another id (RAFCON's `change_state_id`).
    fn _set_state_id(&self, state_id: String) -> PyResult<()> {
        let Some((doc, path)) = self.place() else { return Err(running_machine_only("change_state_id")) };
        let mut d = doc.get().lock();
        if path.len() != 1 {
            return Err(PyNotImplementedError::new_err(
                "change_state_id of a state inside a container: rafcon-rs gives ids to states before they are added",
            ));
        }
        let new = StateId::new(state_id);
        Arc::make_mut(&mut d.sm.root).id = new.clone();
        let moved = d.take_objects(&path);
        drop(d);
        let new_root = StatePath::root(new);
        let moved = moved.into_iter().map(|(p, o, l)| (rebase_path(&p, &path, &new_root), o, l)).collect();
        Python::attach(|py| rebind_all(py, &doc, moved));
        Ok(())
    }

    #[getter]
    fn description(&self) -> PyResult<Option<String>> {
        Ok(self.model()?.effective_description().map(str::to_string))
    }

    fn _set_description(&self, py: Python<'_>, description: Option<String>) -> PyResult<()> {
        self.edit(py, "setting description", |p| Edit::SetDescription { path: p.clone(), description }).map(|_| ())
    }

    #[getter]
    fn semantic_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.model()?.semantic_data, false)
    }

    fn _set_semantic_data(&self, py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<()> {
        let data = model_value(data);
        self.edit(py, "setting semantic_data", |p| Edit::SetSemanticData { path: p.clone(), data }).map(|_| ())
    }

    /// Outcome id → `Outcome`.
    #[getter]
    fn outcomes<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let state = slf.borrow().model()?;
        let d = PyDict::new(py);
        let owner = slf.clone().into_any();
        for o in state.outcomes.values() {
            d.set_item(o.id.0, outcome_object(py, o, Some(&owner))?)?;
        }
        Ok(d)
    }

    #[getter]
    fn input_data_ports<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let state = slf.borrow().model()?;
        ports_dict(slf.py(), &classes(slf.py())?.input_port, &state.input_data_ports, slf.as_any())
    }

    #[getter]
    fn output_data_ports<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let state = slf.borrow().model()?;
        ports_dict(slf.py(), &classes(slf.py())?.output_port, &state.output_data_ports, slf.as_any())
    }

    /// The containing state; for the root the `StateMachine` (if there is one); `None` for a new state.
    #[getter]
    fn parent<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let py = slf.py();
        let this = slf.borrow();
        match &this.bind {
            Binding::Running(r) => {
                if let Some(p) = r.parent.get() {
                    return Ok(Some(p.bind(py).clone()));
                }
                let made = match r.ctx.parent() {
                    Some(p) => live_object(py, &r.ctx, p)?,
                    None => this.machine_object(py, slf.clone().into_any())?,
                };
                Ok(Some(r.parent.get_or_init(|| made.unbind()).bind(py).clone()))
            }
            Binding::Live(l) => match l.r.path.parent() {
                Some(pp) => Ok(l.ctx.state_ref(&pp).map(|p| live_object(py, &l.ctx, p)).transpose()?),
                None => Ok(Some(this.machine_object(py, slf.clone().into_any())?)),
            },
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                drop(this);
                match path.parent() {
                    Some(pp) => Ok(Some(model_object(py, &doc, &pp)?.into_any())),
                    None => Ok(doc.get().lock().machine.as_ref().map(|m| m.bind(py).clone())),
                }
            }
            Binding::Empty => Ok(None),
        }
    }

    #[getter]
    fn is_root_state(&self) -> bool {
        match &self.bind {
            Binding::Model(loc) => lock_loc(loc).path.len() == 1,
            _ => self.path().is_none_or(|p| p.len() == 1),
        }
    }

    /// The outcome the state last finished with (spec 4.4; docs/scripts.md says when it is known).
    #[getter]
    fn final_outcome<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let py = slf.py();
        let this = slf.borrow();
        let o = match &this.bind {
            Binding::Running(r) => r.ctx.final_outcome(),
            Binding::Live(l) => l.r.final_outcome.clone(),
            Binding::Model(_) => this.run_info(|info, path| info.final_outcome.get(path).cloned()),
            Binding::Empty => None,
        };
        drop(this);
        o.map(|o| outcome_object(py, &o, Some(slf.as_any()))).transpose()
    }

    #[getter]
    fn preempted(&self) -> bool {
        self.flag(Flag::Preempted)
    }

    #[getter]
    fn paused(&self) -> bool {
        self.flag(Flag::Paused)
    }

    #[getter]
    fn started(&self) -> bool {
        self.flag(Flag::Started)
    }

    #[getter]
    fn _preempted(&self) -> StateEvent {
        self.event(EventKind::Preempted)
    }

    #[getter]
    fn _paused(&self) -> StateEvent {
        self.event(EventKind::Paused)
    }

    #[getter]
    fn _started(&self) -> StateEvent {
        self.event(EventKind::Started)
    }

    /// Preempted or paused (RAFCON's multi-event behind `wait_for_interruption`).
    #[getter]
    fn _interrupted(&self) -> StateEvent {
        self.event(EventKind::Interrupted)
    }

    /// Preempted or started (behind `wait_for_unpause`).
    #[getter]
    fn _unpaused(&self) -> StateEvent {
        self.event(EventKind::Unpaused)
    }

    /// Sleeps up to `time` seconds (forever if None), returning True at once when preempted.
    #[pyo3(signature = (time = None))]
    fn preemptive_wait(&self, py: Python<'_>, time: Option<f64>) -> bool {
        self.wait(py, Wait::Preemption, time)
    }

    #[pyo3(signature = (timeout = None))]
    fn wait_for_interruption(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        self.wait(py, Wait::Interruption, timeout)
    }

    #[pyo3(signature = (timeout = None))]
    fn wait_for_unpause(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        self.wait(py, Wait::Unpause, timeout)
    }

    /// The inputs of this run (`inputs` itself in a script); a container's inputs of its current or last run;
    /// a held machine's state: its inputs of the last run.
    #[getter]
    fn input_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.bind {
            Binding::Running(r) => Ok(r.inputs.bind(py).clone()),
            Binding::Live(l) => match l.r.inputs() {
                Some(v) => values_dict(py, v.named_inputs(&l.r.state)),
                None => Ok(PyDict::new(py)),
            },
            Binding::Model(_) => {
                if let Some(d) = self.run_info(|info, path| info.script_dicts.get(path).map(|d| d.inputs.clone_ref(py)))
                {
                    return Ok(d.into_bound(py));
                }
                let named = self.run_info(|info, path| info.inputs.get(path).map(|(s, v)| v.named_inputs(s)));
                values_dict(py, named.unwrap_or_default())
            }
            Binding::Empty => Ok(PyDict::new(py)),
        }
    }

    /// The outputs of this run (`outputs` itself in a script, unless the state has no output ports); a
    /// container's outputs once it finished, else its output defaults; a held machine's state: its outputs of
    /// the last run.
    #[getter]
    fn output_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.bind {
            Binding::Running(r) => Ok(r.outputs.bind(py).clone()),
            // An execution state's outputs are not kept (docs/scripts.md).
            Binding::Live(l) if l.r.state.state_type().has_script() => Ok(PyDict::new(py)),
            Binding::Live(l) => {
                let named = match l.r.outputs() {
                    Some(v) => v.named_outputs(&l.r.state),
                    None => {
                        let s = &l.r.state;
                        PortValues::from_ports(&s.output_data_ports, |p| match s.library() {
                            Some(lib) => lib.effective_output_default(p).clone(),
                            None => p.default_value.clone(),
                        })
                        .named_outputs(s)
                    }
                };
                values_dict(py, named)
            }
            Binding::Model(_) => {
                if let Some(d) =
                    self.run_info(|info, path| info.script_dicts.get(path).map(|d| d.outputs.clone_ref(py)))
                {
                    return Ok(d.into_bound(py));
                }
                let named = self.run_info(|info, path| info.outputs.get(path).map(|(s, v)| v.named_outputs(s)));
                values_dict(py, named.unwrap_or_default())
            }
            Binding::Empty => Ok(PyDict::new(py)),
        }
    }

    /// `logging.getLogger("rafcon.<state name>")`.
    #[getter]
    fn logger(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Binding::Running(r) = &self.bind
            && let Some(l) = r.logger.get()
        {
            return Ok(l.clone_ref(py));
        }
        let l = py.import("logging")?.getattr("getLogger")?.call1((logger_name(&self.model()?.name),))?.unbind();
        match &self.bind {
            Binding::Running(r) => Ok(r.logger.get_or_init(|| l).clone_ref(py)),
            _ => Ok(l),
        }
    }

    /// A dict kept for the state between its runs (not stored on disk).
    #[getter]
    fn persistent_variables(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        let Binding::Running(r) = &self.bind else {
            return Err(PyAttributeError::new_err("persistent_variables belong to the running state (self)"));
        };
        let key = r.ctx.persistence_key();
        let mut map = r.persistent.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        Ok(map.entry(key).or_insert_with(|| PyDict::new(py).unbind()).clone_ref(py))
    }

    /// RAFCON's run id of the state's activation, if it runs or ran.
    #[getter]
    fn run_id(&self) -> Option<u64> {
        match &self.bind {
            Binding::Running(r) => Some(r.ctx.run_id()),
            Binding::Live(l) => l.r.run_id(),
            _ => None,
        }
    }

    /// The folder the state was loaded from or saved to.
    #[getter]
    fn file_system_path(&self) -> Option<String> {
        if let Some((doc, path)) = self.place() {
            let d = doc.get().lock();
            return d.folders.get(&path).map(|p| p.display().to_string());
        }
        let (ctx, path) = (self.ctx()?, self.path()?);
        ctx.state_folder(path).map(|p| p.display().to_string())
    }

    /// RAFCON's `StateExecutionStatus` name.
    fn _status(&self) -> &'static str {
        match &self.bind {
            Binding::Running(r) => r.ctx.status().name(),
            Binding::Live(l) => l.r.status().name(),
            Binding::Model(_) => {
                self.run_info(|info, path| info.status.get(path).map(|s| s.name())).unwrap_or("INACTIVE")
            }
            Binding::Empty => "INACTIVE",
        }
    }

    /// The path of state ids (or names) from the root, `appendix` added (RAFCON's `get_path`).
    #[pyo3(signature = (appendix = None, by_name = false))]
    fn get_path(&self, appendix: Option<&str>, by_name: bool) -> PyResult<String> {
        let mut path = match &self.bind {
            Binding::Running(r) if by_name => r.ctx.path_names(),
            Binding::Live(l) if by_name => l.ctx.names_of(&l.r.path),
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let d = doc.get().lock();
                if by_name { d.sm.names_of(&path) } else { path.to_string() }
            }
            _ => match self.path() {
                Some(p) => p.to_string(),
                None => {
                    let s = self.model()?;
                    if by_name { s.name.clone() } else { s.id.as_str().to_string() }
                }
            },
        };
        if let Some(a) = appendix {
            path.push('/');
            path.push_str(a);
        }
        Ok(path)
    }

    /// The state that ran before this one (spec 4.4), with its `final_outcome`.
    fn get_previously_executed_state<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Binding::Running(r) = &self.bind else {
            return Err(PyRuntimeError::new_err(
                "get_previously_executed_state() is asked of the running state (self)",
            ));
        };
        match r.ctx.previously_executed_state() {
            Some(prev) => Ok(Some(live_object(py, &r.ctx, prev)?)),
            // RAFCON compat (spec 4.4): RAFCON's history lookup fails where no record precedes.
            None => Err(PyAttributeError::new_err("'NoneType' object has no attribute 'state_reference'")),
        }
    }

    /// The `StateMachine` the state belongs to (`None` for a state of no machine).
    fn get_state_machine<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let py = slf.py();
        if let Some((doc, _)) = slf.borrow().place() {
            return Ok(doc.get().lock().machine.as_ref().map(|m| m.bind(py).clone()));
        }
        if slf.borrow().ctx().is_none() {
            return Ok(None);
        }
        let root = Self::root_object(slf)?;
        let m = slf.borrow().machine_object(py, root)?;
        Ok(Some(m))
    }

    // ----------------------------------------------------------------------------------- outcomes, ports

    /// Adds an outcome and returns its id.
    #[pyo3(signature = (name, outcome_id = None))]
    fn _add_outcome(&self, py: Python<'_>, name: String, outcome_id: Option<i64>) -> PyResult<i64> {
        match self.edit(py, "add_outcome", |p| Edit::AddOutcome {
            path: p.clone(),
            id: outcome_id.map(OutcomeId),
            name,
        })? {
            Edit::AddOutcome { id: Some(id), .. } => Ok(id.0),
            _ => Err(value_error("add_outcome: no id was assigned")),
        }
    }

    fn _remove_outcome(&self, py: Python<'_>, outcome_id: i64) -> PyResult<()> {
        self.edit(py, "remove_outcome", |p| Edit::RemoveOutcome { path: p.clone(), id: OutcomeId(outcome_id) })
            .map(|_| ())
    }

    fn _rename_outcome(&self, py: Python<'_>, outcome_id: i64, name: String) -> PyResult<()> {
        self.edit(py, "renaming an outcome", |p| Edit::RenameOutcome {
            path: p.clone(),
            id: OutcomeId(outcome_id),
            name,
        })
        .map(|_| ())
    }

    /// Adds an input (`kind` "input"), output ("output") port or scoped variable ("scoped") and returns its id.
    #[pyo3(signature = (kind, name, data_type = None, default_value = None, data_port_id = None))]
    fn _add_port(
        &self,
        py: Python<'_>,
        kind: &str,
        name: String,
        data_type: Option<&Bound<'_, PyAny>>,
        default_value: Option<&Bound<'_, PyAny>>,
        data_port_id: Option<i64>,
    ) -> PyResult<i64> {
        let kind = port_kind(kind)?;
        let data_type = data_type_of(data_type)?;
        let default_value = default_value.map(model_value).unwrap_or(Value::None);
        let what = format!("add {}", kind.label());
        match self.edit(py, &what, |p| Edit::AddPort {
            path: p.clone(),
            kind,
            id: data_port_id.map(DataPortId),
            name,
            data_type,
            default_value,
        })? {
            Edit::AddPort { id: Some(id), .. } => Ok(id.0),
            _ => Err(value_error("add port: no id was assigned")),
        }
    }

    fn _remove_port(&self, py: Python<'_>, kind: &str, data_port_id: i64) -> PyResult<()> {
        let kind = port_kind(kind)?;
        self.edit(py, "remove port", |p| Edit::RemovePort { path: p.clone(), kind, id: DataPortId(data_port_id) })
            .map(|_| ())
    }

    fn _rename_port(&self, py: Python<'_>, kind: &str, data_port_id: i64, name: String) -> PyResult<()> {
        let kind = port_kind(kind)?;
        self.edit(py, "rename port", |p| Edit::RenamePort { path: p.clone(), kind, id: DataPortId(data_port_id), name })
            .map(|_| ())
    }

    /// Changes a port's type (and default value, if given; `keep_default`: the default stays as it is, as
    /// RAFCON's `data_type` setter leaves it).
    #[pyo3(signature = (kind, data_port_id, data_type, default_value = None, keep_default = false))]
    fn _set_port_type(
        &self,
        py: Python<'_>,
        kind: &str,
        data_port_id: i64,
        data_type: &Bound<'_, PyAny>,
        default_value: Option<&Bound<'_, PyAny>>,
        keep_default: bool,
    ) -> PyResult<()> {
        let kind = port_kind(kind)?;
        let data_type = data_type_of(Some(data_type))?;
        let default_value = default_value.map(model_value);
        self.edit(py, "set port type", |p| Edit::SetPortType {
            path: p.clone(),
            kind,
            id: DataPortId(data_port_id),
            data_type,
            default_value,
            keep_default,
        })
        .map(|_| ())
    }

    fn _set_port_default(
        &self,
        py: Python<'_>,
        kind: &str,
        data_port_id: i64,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let kind = port_kind(kind)?;
        let default_value = model_value(value);
        self.edit(py, "set port default", |p| Edit::SetPortDefault {
            path: p.clone(),
            kind,
            id: DataPortId(data_port_id),
            default_value,
        })
        .map(|_| ())
    }

    /// A library state's runtime value of an input (`kind` "input") or output port and its use flag.
    fn _set_runtime_value(
        &self,
        py: Python<'_>,
        kind: &str,
        data_port_id: i64,
        value: &Bound<'_, PyAny>,
        use_runtime_value: bool,
    ) -> PyResult<()> {
        let kind = port_kind(kind)?;
        let value = model_value(value);
        self.edit(py, "set runtime value", |p| Edit::SetRuntimeValue {
            path: p.clone(),
            kind,
            id: DataPortId(data_port_id),
            value,
            use_runtime_value,
        })
        .map(|_| ())
    }

    /// The port object of kind "input", "output" or "scoped" with this id, or `None`.
    fn _port<'py>(slf: &Bound<'py, Self>, kind: &str, data_port_id: i64) -> PyResult<Option<Bound<'py, PyAny>>> {
        let py = slf.py();
        let kind = port_kind(kind)?;
        let state = slf.borrow().model()?;
        let c = classes(py)?;
        let cls = match kind {
            PortKind::Input => &c.input_port,
            PortKind::Output => &c.output_port,
            PortKind::Scoped => &c.scoped_variable,
        };
        match state.ports(kind).and_then(|m| m.get(&DataPortId(data_port_id))) {
            Some(p) => Ok(Some(port_object(py, cls, p, slf.as_any())?)),
            None => Ok(None),
        }
    }

    fn _get_script_text(&self) -> PyResult<Option<String>> {
        Ok(self.model()?.script().map(|s| s.to_string()))
    }

    fn _set_script_text(&self, py: Python<'_>, text: Option<String>) -> PyResult<()> {
        self.edit(py, "setting script_text", |p| Edit::SetScript { path: p.clone(), script: text }).map(|_| ())
    }

    // ----------------------------------------------------------------------------------- containers

    /// The children by id, as they are now (edits included).
    fn _states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.bind {
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let ids: Vec<StateId> = {
                    let dd = doc.get().lock();
                    let s = dd.sm.state(&path).map_err(|_| gone(&path))?;
                    s.children().map(|c| c.id.clone()).collect()
                };
                for id in ids {
                    d.set_item(id.as_str(), model_object(py, &doc, &path.child(&id))?)?;
                }
            }
            Binding::Live(l) => {
                let current = self.current("states")?;
                for child in current.children() {
                    if let Some(r) = l.ctx.state_ref(&l.r.path.child(&child.id)) {
                        d.set_item(child.id.as_str(), live_object(py, &l.ctx, r)?)?;
                    }
                }
            }
            _ => {}
        }
        Ok(d)
    }

    /// The child with this id, or `None` (without making objects of the others).
    fn _state<'py>(&self, py: Python<'py>, state_id: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.bind {
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let id = StateId::new(state_id);
                let exists = doc.get().lock().sm.state(&path).map_err(|_| gone(&path))?.child(&id).is_some();
                if !exists {
                    return Ok(None);
                }
                Ok(Some(model_object(py, &doc, &path.child(&id))?.into_any()))
            }
            _ => Ok(self._states(py)?.get_item(state_id)?),
        }
    }

    fn _start_state_id(&self) -> PyResult<Option<String>> {
        let state = self.current("start_state_id")?;
        Ok(state
            .container()
            .and_then(|c| c.start_transition())
            .map(|t| t.to_state.as_ref().unwrap_or(&state.id).as_str().to_string()))
    }

    fn _transitions<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let d = PyDict::new(py);
        let state = slf.borrow().current("transitions")?;
        let cls = classes(py)?.transition.bind(py);
        for t in state.container().map(|c| c.transitions.values()).into_iter().flatten() {
            let args = (
                slf,
                t.from_state.as_ref().map(|s| s.as_str()),
                t.from_outcome.map(|o| o.0),
                t.to_state.as_ref().map(|s| s.as_str()),
                t.to_outcome.map(|o| o.0),
                t.id.0,
            );
            d.set_item(t.id.0, cls.call_method1("_of", args)?)?;
        }
        Ok(d)
    }

    /// Whether this container has a transition (`kind` "transition") or a data flow ("data_flow") with the
    /// id: what RAFCON's id checks ask, without making every element's object (building a chain of 10,000
    /// states would be quadratic).
    fn _has_connection(&self, kind: &str, id: i64) -> PyResult<bool> {
        let state = self.current("transitions")?;
        let Some(c) = state.container() else { return Ok(false) };
        Ok(match kind {
            "transition" => c.transitions.contains_key(&TransitionId(id)),
            _ => c.data_flows.contains_key(&DataFlowId(id)),
        })
    }

    fn _data_flows<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let d = PyDict::new(py);
        let state = slf.borrow().current("data_flows")?;
        let cls = classes(py)?.data_flow.bind(py);
        for f in state.container().map(|c| c.data_flows.values()).into_iter().flatten() {
            let args = (slf, f.from_state.as_str(), f.from_key.0, f.to_state.as_str(), f.to_key.0, f.id.0);
            d.set_item(f.id.0, cls.call_method1("_of", args)?)?;
        }
        Ok(d)
    }

    fn _scoped_variables<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let cls = &classes(py)?.scoped_variable;
        let state = slf.borrow().current("scoped_variables")?;
        match state.scoped_variables() {
            Some(v) => ports_dict(py, cls, v, slf.as_any()),
            None => Ok(PyDict::new(py)),
        }
    }

    /// `str(port id) + state id` → `ScopedData`, as the container's scoped data is now (while it runs) or
    /// was when its last run ended (RAFCON keeps the table on the state object); empty if it never ran.
    fn _scoped_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let writes = match &self.bind {
            Binding::Live(l) => l.ctx.scoped_writes(&l.r.path),
            Binding::Model(_) => self.run_history(|history, path| {
                let run = history.last_container_run(path)?;
                Some(history.scoped_writes(run))
            }),
            _ => None,
        };
        let Some(writes) = writes else { return Ok(PyDict::new(py)) };
        let state = self.current("scoped_data")?;
        scoped_data_dict(py, &state, &OrderedScoped::from_writes(&state, &writes))
    }

    /// Adds a state made with RAFCON's classes and returns its id; the object now stands for the child.
    fn _add_state(slf: &Bound<'_, Self>, state: &Bound<'_, PyAny>) -> PyResult<String> {
        let py = slf.py();
        let (new, child_doc, child_path) = Self::state_to_add(state)?;
        let this = slf.borrow();
        if let Some((doc, path)) = this.place() {
            drop(this);
            if doc.is(&child_doc) && child_path.is_prefix_of(&path) {
                return Err(value_error("a state cannot be added to itself"));
            }
            let result = doc
                .get()
                .lock()
                .edit(Edit::AddState { parent: path.clone(), state: Box::new(new), index: None })
                .map(|a| a.edit);
            let result = match result {
                Err(EditError::Violates(found)) if Self::only_its_own(&child_doc, &path, &found) => {
                    // RAFCON compat: spec 2.10: adding a state does not check its content again; what it holds
                    // already (data flows attached as the loader attaches them) comes along.
                    let again = State::clone(&child_doc.get().lock().sm.root);
                    let add = Edit::AddState { parent: path.clone(), state: Box::new(again), index: None };
                    doc.get().lock().edit_unchecked(add)
                }
                other => other,
            };
            let id = match result.map_err(|e| edit_error(py, e))? {
                Edit::AddState { state, .. } => state.id.clone(),
                _ => return Err(value_error("add_state: unexpected result")),
            };
            let moved = child_doc.get().lock().take_objects(&child_path);
            let to = path.child(&id);
            let moved = moved.into_iter().map(|(p, o, l)| (rebase_path(&p, &child_path, &to), o, l)).collect();
            rebind_all(py, &doc, moved);
            return Ok(id.as_str().to_string());
        }
        let edit =
            this.edit(py, "add_state", |p| Edit::AddState { parent: p.clone(), state: Box::new(new), index: None })?;
        match edit {
            Edit::AddState { state, .. } => Ok(state.id.as_str().to_string()),
            _ => Err(value_error("add_state: unexpected result")),
        }
    }

    /// Removes a child with its transitions and data flows; returns its object, now the root of a machine
    /// of its own (a held machine's state) or `None` (a running machine's).
    fn _remove_state<'py>(slf: &Bound<'py, Self>, state_id: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let py = slf.py();
        let this = slf.borrow();
        let Some((doc, path)) = this.place() else {
            this.edit(py, "remove_state", |p| Edit::RemoveState { path: p.child(&StateId::new(state_id)) })?;
            return Ok(None);
        };
        drop(this);
        let child = path.child(&StateId::new(state_id));
        let removed = {
            let mut d = doc.get().lock();
            let state = d.sm.state(&child).map_err(|e| value_error(e.to_string()))?.clone();
            d.edit(Edit::RemoveState { path: child.clone() }).map_err(|e| edit_error(py, e))?;
            (state, d.take_objects(&child))
        };
        let (state, moved) = removed;
        let new_doc =
            Doc::new(py, StateMachine { root: state, ..StateMachine::new(State::new(StateType::Execution, "")) })?;
        let root = StatePath::root(StateId::new(state_id));
        let moved = moved.into_iter().map(|(p, o, l)| (rebase_path(&p, &child, &root), o, l)).collect();
        rebind_all(py, &new_doc, moved);
        Ok(Some(model_object(py, &new_doc, &root)?.into_any()))
    }

    /// Adds a transition and returns its id; `from_state_id`/`from_outcome` None make it the start
    /// transition, `to_state_id` None (or this container's id) leads to this container's outcome `to_outcome`.
    #[pyo3(signature = (from_state_id, from_outcome, to_state_id, to_outcome, transition_id = None))]
    fn _add_transition(
        &self,
        py: Python<'_>,
        from_state_id: Option<&str>,
        from_outcome: Option<i64>,
        to_state_id: Option<&str>,
        to_outcome: Option<i64>,
        transition_id: Option<i64>,
    ) -> PyResult<i64> {
        let own = self.model()?.id.clone();
        let edit = self.edit(py, "add_transition", |p| Edit::AddTransition {
            container: p.clone(),
            id: transition_id.map(TransitionId),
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

    fn _remove_transition(&self, py: Python<'_>, transition_id: i64) -> PyResult<()> {
        let id = TransitionId(transition_id);
        self.edit(py, "remove_transition", |p| Edit::RemoveTransition { container: p.clone(), id }).map(|_| ())
    }

    /// Rewires transition `transition_id` (all four ends given).
    fn _modify_transition(
        &self,
        py: Python<'_>,
        transition_id: i64,
        from_state_id: Option<&str>,
        from_outcome: Option<i64>,
        to_state_id: Option<&str>,
        to_outcome: Option<i64>,
    ) -> PyResult<()> {
        let own = self.model()?.id.clone();
        self.edit(py, "modify transition", |p| Edit::ModifyTransition {
            container: p.clone(),
            id: TransitionId(transition_id),
            from_state: from_state_id.map(StateId::new),
            from_outcome: from_outcome.map(OutcomeId),
            to_state: to_state_id.map_or(own, StateId::new),
            to_outcome: to_outcome.map(OutcomeId),
        })
        .map(|_| ())
    }

    #[pyo3(signature = (from_state_id, from_data_port_id, to_state_id, to_data_port_id, data_flow_id = None))]
    fn _add_data_flow(
        &self,
        py: Python<'_>,
        from_state_id: &str,
        from_data_port_id: i64,
        to_state_id: &str,
        to_data_port_id: i64,
        data_flow_id: Option<i64>,
    ) -> PyResult<i64> {
        let edit = self.edit(py, "add_data_flow", |p| Edit::AddDataFlow {
            container: p.clone(),
            id: data_flow_id.map(DataFlowId),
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

    /// Attaches a data flow without the model's rules, as the loader attaches the data flows of a file (they
    /// may name states or ports that do not exist: spec 2.10). For tools that make such machines through the
    /// API (tools/differential.py); held machines only.
    fn _attach_data_flow(
        &self,
        py: Python<'_>,
        from_state_id: &str,
        from_data_port_id: i64,
        to_state_id: &str,
        to_data_port_id: i64,
        data_flow_id: i64,
    ) -> PyResult<()> {
        let Some((doc, path)) = self.place() else {
            return Err(value_error("_attach_data_flow: only for states of a held machine"));
        };
        let edit = Edit::AddDataFlow {
            container: path,
            id: Some(DataFlowId(data_flow_id)),
            from_state: StateId::new(from_state_id),
            from_key: DataPortId(from_data_port_id),
            to_state: StateId::new(to_state_id),
            to_key: DataPortId(to_data_port_id),
        };
        let result = doc.get().lock().edit_unchecked(edit);
        result.map(|_| ()).map_err(|e| edit_error(py, e))
    }

    fn _remove_data_flow(&self, py: Python<'_>, data_flow_id: i64) -> PyResult<()> {
        let id = DataFlowId(data_flow_id);
        self.edit(py, "remove_data_flow", |p| Edit::RemoveDataFlow { container: p.clone(), id }).map(|_| ())
    }

    fn _modify_data_flow(
        &self,
        py: Python<'_>,
        data_flow_id: i64,
        from_state_id: &str,
        from_data_port_id: i64,
        to_state_id: &str,
        to_data_port_id: i64,
    ) -> PyResult<()> {
        self.edit(py, "modify data flow", |p| Edit::ModifyDataFlow {
            container: p.clone(),
            id: DataFlowId(data_flow_id),
            from_state: StateId::new(from_state_id),
            from_key: DataPortId(from_data_port_id),
            to_state: StateId::new(to_state_id),
            to_key: DataPortId(to_data_port_id),
        })
        .map(|_| ())
    }

    /// Moves children (and scoped variables) into a new hierarchy state; returns its object and RAFCON's id
    /// counters `(transition, data flow)` after (new ids are drawn from `counters`, as RAFCON draws them).
    #[pyo3(signature = (state_ids, scoped_variable_ids = Vec::new(), new_state_id = None, name = None, counters = None))]
    fn _group<'py>(
        slf: &Bound<'py, Self>,
        state_ids: Vec<String>,
        scoped_variable_ids: Vec<i64>,
        new_state_id: Option<String>,
        name: Option<String>,
        counters: Option<Counters>,
    ) -> PyResult<(Bound<'py, PyAny>, Option<Counters>)> {
        let py = slf.py();
        let Some((doc, path)) = slf.borrow().place() else { return Err(running_machine_only("group_states")) };
        let states: Vec<StateId> = state_ids.iter().map(StateId::new).collect();
        let edit = Edit::Group {
            container: path.clone(),
            states: states.clone(),
            scoped_variables: scoped_variable_ids.into_iter().map(DataPortId).collect(),
            new_state_id: new_state_id.map(StateId::new),
            name,
            counters: counters.map(|(transition, data_flow)| IdCounters { transition, data_flow }),
            counters_after: None,
        };
        let mut d = doc.get().lock();
        let (gid, after) = match d.edit(edit).map_err(|e| edit_error(py, e))?.edit {
            Edit::Group { new_state_id: Some(g), counters_after, .. } => (g, counters_after),
            _ => return Err(value_error("group_states: no id was assigned")),
        };
        let group = path.child(&gid);
        let mut moved = Vec::new();
        for s in &states {
            let from = path.child(s);
            moved.extend(
                d.take_objects(&from).into_iter().map(|(p, o, l)| (rebase_path(&p, &from, &group.child(s)), o, l)),
            );
        }
        drop(d);
        rebind_all(py, &doc, moved);
        let after = after.map(|c| (c.transition, c.data_flow));
        Ok((model_object(py, &doc, &group)?.into_any(), after))
    }

    /// Dissolves the container state `state_id` into this container; returns RAFCON's id counters
    /// `(transition, data flow)` after (new ids are drawn from `counters`).
    #[pyo3(signature = (state_id, counters = None))]
    fn _ungroup(slf: &Bound<'_, Self>, state_id: &str, counters: Option<Counters>) -> PyResult<Option<Counters>> {
        let py = slf.py();
        let Some((doc, path)) = slf.borrow().place() else { return Err(running_machine_only("ungroup_state")) };
        let group = path.child(&StateId::new(state_id));
        let mut d = doc.get().lock();
        let edit = Edit::Ungroup {
            path: group.clone(),
            counters: counters.map(|(transition, data_flow)| IdCounters { transition, data_flow }),
            counters_after: None,
        };
        let after = match d.edit(edit).map_err(|e| edit_error(py, e))?.edit {
            Edit::Ungroup { counters_after, .. } => counters_after.map(|c| (c.transition, c.data_flow)),
            _ => None,
        };
        let taken = d.take_objects(&group);
        let mut moved = Vec::new();
        let mut orphans = Vec::new();
        for (p, o, l) in taken {
            let new = rebase_path(&p, &group, &path);
            if p != group && d.sm.state(&new).is_ok() {
                moved.push((new, o, l));
            } else {
                orphans.push((p, o, l));
            }
        }
        drop(d);
        rebind_all(py, &doc, moved);
        // What is no longer in the machine keeps a copy of its own.
        detach_all(py, orphans)?;
        Ok(after)
    }

    /// Changes the type of child `state_id` (RAFCON's `change_state_type`): returns the child's new object.
    fn _change_child_type<'py>(slf: &Bound<'py, Self>, state_id: &str, kind: &str) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let t = StateType::parse(kind).ok_or_else(|| value_error(format!("unknown state class {kind}")))?;
        let Some((doc, path)) = slf.borrow().place() else { return Err(running_machine_only("change_state_type")) };
        let child = path.child(&StateId::new(state_id));
        let mut d = doc.get().lock();
        let before = d.sm.state(&child).map_err(|e| value_error(e.to_string()))?.clone();
        d.edit(Edit::ChangeStateType { path: child.clone(), state_type: t }).map_err(|e| edit_error(py, e))?;
        let taken = d.take_objects(&child);
        drop(d);
        let mut keep = Vec::new();
        let mut old = Vec::new();
        for (p, o, l) in taken {
            if p == child {
                old.push((p, o, l));
            } else if doc.get().lock().sm.state(&p).is_ok() {
                keep.push((p, o, l));
            } else {
                old.push((p, o, l));
            }
        }
        rebind_all(py, &doc, keep);
        // The old object keeps the state as it was, in a machine of its own.
        if let Some((_, o, l)) = old.iter().find(|(p, _, _)| *p == child) {
            let own = Doc::new(
                py,
                StateMachine { root: before.clone(), ..StateMachine::new(State::new(StateType::Execution, "")) },
            )?;
            let root = StatePath::root(before.id.clone());
            rebind_all(py, &own, vec![(root, o.clone_ref(py), l.clone())]);
        }
        Ok(model_object(py, &doc, &child)?.into_any())
    }

    // ----------------------------------------------------------------------------------- decider

    /// The barrier's children as they finished: (state id, name, Outcome, error or None).
    fn _decider_results<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        if let Binding::Running(r) = &self.bind
            && let Some(info) = r.ctx.decider()
        {
            for b in &info.results {
                let error = match &b.error {
                    Some(e) => to_py(py, e, false)?,
                    None => py.None().into_bound(py),
                };
                out.append((b.state_id.as_str(), b.name.as_str(), outcome_object(py, &b.outcome, None)?, error))?;
            }
        }
        Ok(out)
    }

    // ----------------------------------------------------------------------------------- library

    /// (library_path, library_name, version).
    fn _library(&self) -> PyResult<(Option<String>, Option<String>, Option<String>)> {
        Ok(match self.model()?.library() {
            Some(l) => (Some(l.library_path.clone()), Some(l.library_name.clone()), l.version.clone()),
            None => (None, None, None),
        })
    }

    /// The library's root state as it runs inside this library state.
    fn _state_copy<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.bind {
            Binding::Live(l) => {
                let Some(content) = l.r.state.library().and_then(|lib| lib.content.clone()) else { return Ok(None) };
                match l.ctx.state_ref(&l.r.path.child(&content.id)) {
                    Some(r) => Ok(Some(live_object(py, &l.ctx, r)?)),
                    None => Ok(None),
                }
            }
            Binding::Model(loc) => {
                let (doc, path) = placed(loc);
                let content =
                    doc.get().lock().sm.state(&path).ok().and_then(|s| s.library().and_then(|l| l.content.clone()));
                match content {
                    Some(c) => Ok(Some(model_object(py, &doc, &path.child(&c.id))?.into_any())),
                    None => Ok(None),
                }
            }
            _ => Ok(None),
        }
    }

    /// (input runtime values, their use flags, output runtime values, their use flags), by port id.
    #[allow(clippy::type_complexity)]
    fn _runtime_values<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let dicts = (PyDict::new(py), PyDict::new(py), PyDict::new(py), PyDict::new(py));
        if let Some(l) = self.model()?.library() {
            for (id, v) in l.input_data_port_runtime_values.iter() {
                dicts.0.set_item(id.0, to_py(py, v, false)?)?;
            }
            for (id, v) in l.use_runtime_value_input_data_ports.iter() {
                dicts.1.set_item(id.0, *v)?;
            }
            for (id, v) in l.output_data_port_runtime_values.iter() {
                dicts.2.set_item(id.0, to_py(py, v, false)?)?;
            }
            for (id, v) in l.use_runtime_value_output_data_ports.iter() {
                dicts.3.set_item(id.0, *v)?;
            }
        }
        Ok(dicts)
    }

    /// The held machine this state belongs to (`rafcon_rs._native.Doc`), `None` for a running machine's.
    fn _doc(&self, py: Python<'_>) -> Option<Py<Doc>> {
        self.place().map(|(d, _)| d.clone_ref(py))
    }

    /// The path of state ids of this state in its held machine, `None` for a running machine's.
    fn _model_path(&self) -> Option<String> {
        self.place().map(|(_, p)| p.to_string())
    }

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        match &self.bind {
            Binding::Running(r) => {
                visit.call(&r.inputs)?;
                visit.call(&r.outputs)?;
                if let Some(p) = r.parent.get() {
                    visit.call(p)?;
                }
                if let Some(l) = r.logger.get() {
                    visit.call(l)?;
                }
            }
            Binding::Model(loc) => {
                if let Ok(l) = loc.try_lock() {
                    visit.call(&l.doc)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn __clear__(&mut self) {
        self.bind = Binding::Empty;
    }
}

/// Objects of states no longer in their machine: each gets a machine of its own with an empty state of its
/// id, so that reading it fails no worse than saying so.
fn detach_all(py: Python<'_>, orphans: Vec<(StatePath, Py<PyAny>, LocRef)>) -> PyResult<()> {
    for (p, o, l) in orphans {
        let id = p.last().cloned().unwrap_or_else(StateId::random);
        let mut s = State::new(StateType::Execution, id.as_str());
        s.id = id.clone();
        let own = Doc::new(py, StateMachine::new(s))?;
        rebind_all(py, &own, vec![(StatePath::root(id), o, l)]);
    }
    Ok(())
}

/// What an event object of a state reads.
#[derive(Clone, Copy)]
enum EventKind {
    Preempted,
    Paused,
    Started,
    Interrupted,
    Unpaused,
}

enum EventSource {
    Running(ScriptContext),
    Live(StateRef),
    Nothing,
}

/// RAFCON's `threading.Event`s of a state (`self._preempted`, `_paused`, `_started`, `_interrupted`,
/// `_unpaused`), read-only: `is_set()` and `wait(timeout)`.
#[pyclass(module = "rafcon_rs._native", name = "StateEvent", frozen)]
pub struct StateEvent {
    source: EventSource,
    kind: EventKind,
}

impl StateEvent {
    fn flags(&self) -> (bool, bool, bool) {
        match &self.source {
            EventSource::Running(c) => (c.preempted(), c.paused(), c.started()),
            EventSource::Live(r) => (r.preempted(), r.paused(), r.started()),
            EventSource::Nothing => (false, false, false),
        }
    }
}

#[pymethods]
impl StateEvent {
    fn is_set(&self) -> bool {
        let (preempted, paused, started) = self.flags();
        match self.kind {
            EventKind::Preempted => preempted,
            EventKind::Paused => paused,
            EventKind::Started => started,
            EventKind::Interrupted => preempted || paused,
            EventKind::Unpaused => preempted || started,
        }
    }

    #[allow(non_snake_case)]
    fn isSet(&self) -> bool {
        self.is_set()
    }

    /// Waits until the event is set or `timeout` passed; whether it is set.
    #[pyo3(signature = (timeout = None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        let t = secs(timeout);
        let wait = |preemption: &dyn Fn(Option<Duration>) -> bool,
                    interruption: &dyn Fn(Option<Duration>) -> bool,
                    unpause: &dyn Fn(Option<Duration>) -> bool| match self.kind {
            EventKind::Preempted => preemption(t),
            EventKind::Paused | EventKind::Interrupted => interruption(t),
            EventKind::Started | EventKind::Unpaused => unpause(t),
        };
        match &self.source {
            EventSource::Running(c) => py.detach(|| {
                wait(&|t| c.preemptive_wait(t), &|t| c.wait_for_interruption(t), &|t| c.wait_for_unpause(t))
            }),
            EventSource::Live(r) => py.detach(|| {
                wait(&|t| r.preemptive_wait(t), &|t| r.wait_for_interruption(t), &|t| r.wait_for_unpause(t))
            }),
            EventSource::Nothing => false,
        };
        self.is_set()
    }

    fn set(&self) -> PyResult<()> {
        Err(PyRuntimeError::new_err(
            "a state's events are read-only in rafcon-rs: the engine sets them (stop or preempt the machine instead)",
        ))
    }

    fn clear(&self) -> PyResult<()> {
        self.set()
    }
}

/// The Python type of a port type name, if Python knows it (`rafcon_rs._native.python_type`).
#[pyfunction]
pub fn python_type(py: Python<'_>, name: &str) -> Option<Py<PyAny>> {
    resolve_type(py, &DataType::new(name)).map(Bound::unbind)
}

/// The `StateMachine` of the state running on this thread (`state_machine_manager.get_active_state_machine()`).
#[pyfunction]
pub fn current_machine(py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
    let Some(ctx) = proxy::current_context() else { return Ok(None) };
    let root_path = StatePath::root(ctx.path().ids()[0].clone());
    let Some(r) = ctx.state_ref(&root_path) else { return Ok(None) };
    let root = live_object(py, &ctx, r)?;
    let machine = root.cast::<StateCore>()?.borrow().machine_object(py, root.clone())?;
    Ok(Some(machine.unbind()))
}

/// The doc's root object (`rafcon_rs._native.root_object(doc)`).
#[pyfunction]
pub fn root_object<'py>(py: Python<'py>, doc: Py<Doc>) -> PyResult<Bound<'py, PyAny>> {
    let root = doc.get().lock().root_path();
    Ok(model_object(py, &doc, &root)?.into_any())
}

/// The object of the state at `path` (ids joined by `/`) in `doc`, or `None`.
#[pyfunction]
pub fn object_at<'py>(py: Python<'py>, doc: Py<Doc>, path: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let Some(p) = StatePath::parse(path) else { return Ok(None) };
    if doc.get().lock().sm.state(&p).is_err() {
        return Ok(None);
    }
    Ok(Some(model_object(py, &doc, &p)?.into_any()))
}
