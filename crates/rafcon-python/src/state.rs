//! RAFCON's state objects (spec 4.4): `StateCore`, the Rust base of the Python class
//! `rafcon.core.states.state.State` (python/rafcon_rs/_rafcon/core/states/), and how its objects are made.
//! One class tree for every use: `self` of a running script, the other states of its machine
//! (`self.parent`, `get_previously_executed_state()`, children), and states a script makes
//! (`ExecutionState("name")`) to add to a running container. Which one an object is, its [`Binding`] says.

use crate::convert::{from_py, resolve_type, to_py, type_name};
use crate::proxy::{self, Persistent, value_error};
use pyo3::exceptions::{PyAttributeError, PyNotImplementedError, PyRuntimeError, PyTypeError};
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyString, PyTuple, PyType};
use pyo3::{PyTraverseError, PyVisit};
use rafcon_engine::{PortValues, ScriptContext, StateRef};
use rafcon_model::{
    DataPort, DataPortId, DataType, Edit, IdMap, Outcome, OutcomeId, State, StateId, StateKind, StatePath, StateType,
};
use std::sync::{Arc, OnceLock};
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
    /// A state a script made, not (yet) part of a machine.
    Detached(Box<Detached>),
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

/// A state made by a script; a library state's content is resolved when it is added to a container.
struct Detached {
    state: State,
    library: Option<(String, String, Option<String>)>,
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
        for t in [
            StateType::Execution,
            StateType::Decider,
            StateType::Hierarchy,
            StateType::BarrierConcurrency,
            StateType::PreemptiveConcurrency,
            StateType::Library,
        ] {
            let cls = table.get_item(t.class_name())?.cast_into::<PyType>()?;
            if !cls.is_subclass(&core)? {
                return Err(PyTypeError::new_err(format!("{} is no subclass of StateCore", t.class_name())));
            }
            states.push((t, cls.unbind()));
        }
        let get = |name: &str| m.getattr(name).map(Bound::unbind);
        Ok(Classes {
            states,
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

/// A new object of `cls` (a subclass of `StateCore`) holding `bind`, made by `StateCore`'s own `tp_new`
/// without calling the class's `__new__` or `__init__` (a script's `self` is not a state it constructs).
fn new_state_object<'py>(py: Python<'py>, state_type: StateType, bind: Binding) -> PyResult<Bound<'py, PyAny>> {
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
        let new = (*core.as_type_ptr()).tp_new.ok_or_else(|| PyTypeError::new_err("StateCore without tp_new"))?;
        Bound::from_owned_ptr_or_err(py, new(cls.as_type_ptr(), args.as_ptr(), std::ptr::null_mut()))?
    };
    obj.cast::<StateCore>()?.borrow_mut().bind = bind;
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
    let obj = new_state_object(py, t, Binding::Running(running))?.cast_into::<StateCore>()?;
    Ok(RunningSelf { obj, slot })
}

/// After a run: keeps `me` for the next run on this thread if nothing refers to it any more — no
/// reference besides `me`, no attribute set, no weak reference — so that no script can tell it from a new
/// object. Making and freeing a Python object costs more than a small script.
pub fn recycle(me: RunningSelf<'_>) {
    let Some(i) = me.slot else { return };
    let ptr = me.obj.as_ptr();
    // SAFETY: `ptr` is a live object (held by `me`) of a subclass of StateCore, whose `dict` and `weakref`
    // slots are at the type's (positive) `tp_dictoffset` / `tp_weaklistoffset` (the dict, if there is one,
    // is a dict); reading them and the reference count needs the interpreter lock, which `me` proves.
    let unobserved = unsafe {
        let tp = ffi::Py_TYPE(ptr);
        let slot = |offset: ffi::Py_ssize_t| {
            (offset > 0).then(|| *ptr.cast::<u8>().offset(offset).cast::<*mut ffi::PyObject>())
        };
        let no_attributes = slot((*tp).tp_dictoffset).is_some_and(|d| d.is_null() || ffi::PyDict_Size(d) == 0);
        let no_weak_references = slot((*tp).tp_weaklistoffset).is_some_and(|w| w.is_null());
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
    new_state_object(py, t, Binding::Live(Live { ctx: ctx.clone(), r }))
}

/// An `Outcome` object (`outcome_id`, `name`).
pub fn outcome_object<'py>(py: Python<'py>, o: &Outcome) -> PyResult<Bound<'py, PyAny>> {
    classes(py)?.outcome.bind(py).call1((o.id.0, o.name.as_str()))
}

fn port_object<'py>(py: Python<'py>, cls: &Py<PyAny>, p: &DataPort) -> PyResult<Bound<'py, PyAny>> {
    let t = resolve_type(py, &p.data_type).unwrap_or_else(|| PyString::new(py, p.data_type.name()).into_any());
    cls.bind(py).call1((p.name.as_str(), t, to_py(py, &p.default_value, false)?, p.id.0))
}

fn ports_dict<'py>(
    py: Python<'py>,
    cls: &Py<PyAny>,
    ports: &IdMap<DataPortId, DataPort>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in ports.values() {
        d.set_item(p.id.0, port_object(py, cls, p)?)?;
    }
    Ok(d)
}

/// Values by port name (inputs or outputs of `state`, `error` included).
fn values_dict<'py>(py: Python<'py>, named: Vec<(String, rafcon_model::Value)>) -> PyResult<Bound<'py, PyDict>> {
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

fn detached_only(what: &str) -> PyErr {
    PyNotImplementedError::new_err(format!(
        "{what} is available on states a script makes (before adding them) in rafcon-rs; states of the running \
         machine change through their container's add_*/remove_* methods"
    ))
}

fn container_only(what: &str) -> PyErr {
    PyNotImplementedError::new_err(format!(
        "{what}: rafcon-rs changes containers of the running machine only (self.parent and the containers \
         reached from it); a container made by a script is added empty"
    ))
}

/// A port type given as a Python type or a name.
fn data_type_of(t: Option<&Bound<'_, PyAny>>) -> PyResult<DataType> {
    match t {
        None => Ok(DataType::new("object")),
        Some(t) if t.is_none() => Ok(DataType::new("object")),
        Some(t) => match t.cast::<PyType>() {
            Ok(t) => Ok(DataType::new(&type_name(t))),
            Err(_) => Ok(DataType::new(&t.str()?.to_string())),
        },
    }
}

impl StateCore {
    /// The state as the model has it.
    fn model(&self) -> PyResult<&State> {
        match &self.bind {
            Binding::Running(r) => Ok(r.ctx.state()),
            Binding::Live(l) => Ok(&l.r.state),
            Binding::Detached(d) => Ok(&d.state),
            Binding::Empty => Err(PyRuntimeError::new_err(
                "this state object was not initialised: call its class's __init__ (e.g. ExecutionState(\"name\"))",
            )),
        }
    }

    fn detached_mut(&mut self, what: &str) -> PyResult<&mut Detached> {
        match &mut self.bind {
            Binding::Detached(d) => Ok(d),
            _ => Err(detached_only(what)),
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

    /// A container of the running machine, for reading it as it is now and changing it.
    fn live_container(&self, what: &str) -> PyResult<(&ScriptContext, &StatePath)> {
        match &self.bind {
            Binding::Live(l) => Ok((&l.ctx, &l.r.path)),
            Binding::Detached(_) => Err(container_only(what)),
            _ => Err(PyRuntimeError::new_err(format!("{what}: {:?} is not a container", self.model()?.name))),
        }
    }

    /// The container as it is now (edits included).
    fn current(&self, what: &str) -> PyResult<Arc<State>> {
        let (ctx, path) = self.live_container(what)?;
        ctx.state_at(path).ok_or_else(|| value_error(format!("{what}: state {path} is no longer in the machine")))
    }

    /// Applies an edit to the running machine (the interpreter lock released meanwhile).
    fn edit(&self, py: Python<'_>, what: &str, make: impl FnOnce(&StatePath) -> Edit) -> PyResult<Edit> {
        let (ctx, path) = self.live_container(what)?;
        let edit = make(path);
        let ctx = ctx.clone();
        let applied = py.detach(move || ctx.edit_machine(edit)).map_err(value_error)?;
        Ok(applied.edit)
    }

    /// The machine object (`StateMachine`) whose root is `root`.
    fn machine_object<'py>(&self, py: Python<'py>, root: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let ctx = self.ctx().ok_or_else(|| PyRuntimeError::new_err("not part of a running machine"))?;
        let root_path = StatePath::root(ctx.path().ids()[0].clone());
        let folder = ctx.state_folder(&root_path).map(|p| p.display().to_string());
        classes(py)?.state_machine.bind(py).call_method1("_running", (root, folder, ctx.machine_run()))
    }

    /// The object of the machine's root state (`slf` itself if it is the root).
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

    fn new_state(&self, py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<State> {
        let core = spec
            .cast::<StateCore>()
            .map_err(|_| value_error("add_state needs a state made with RAFCON's state classes"))?
            .borrow();
        let Binding::Detached(d) = &core.bind else {
            return Err(value_error(format!(
                "add_state needs a new state (ExecutionState(...), LibraryState(...), ...); {:?} is part of a machine \
                 already",
                core.model()?.name
            )));
        };
        let mut state = d.state.clone();
        if let Some((lp, ln, _)) = &d.library {
            let (ctx, _) = self.live_container("add_state")?;
            let (lp2, ln2, ctx) = (lp.clone(), ln.clone(), ctx.clone());
            let (content, version) = py.detach(move || ctx.library(&lp2, &ln2)).map_err(value_error)?;
            let mut lib = rafcon_model::LibraryState::new(lp.clone(), ln.clone());
            lib.version = version;
            let mut made = rafcon_model::edit::library_state(state.name.clone(), lib, content);
            made.id = state.id.clone();
            state = made;
        }
        Ok(state)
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
            _ => false,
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

    /// Makes this object a new state of the model type `kind` (the constructors of the state classes).
    #[pyo3(signature = (kind, name = None, state_id = None))]
    fn _detach(&mut self, kind: &str, name: Option<String>, state_id: Option<String>) -> PyResult<()> {
        let t = StateType::parse(kind).ok_or_else(|| value_error(format!("unknown state class {kind}")))?;
        let mut state = if t == StateType::Decider { State::new_decider() } else { State::new(t, "") };
        if let Some(id) = state_id {
            state.id = StateId::new(id);
        }
        state.name = name.unwrap_or_else(|| format!("{} {}", t.class_name(), state.id));
        self.bind = Binding::Detached(Box::new(Detached { state, library: None }));
        Ok(())
    }

    /// The outcomes of a new state: `aborted` and `preempted` plus these (RAFCON's `outcomes=` argument).
    fn _set_outcomes(&mut self, outcomes: Vec<(i64, String)>) -> PyResult<()> {
        let d = self.detached_mut("outcomes")?;
        d.state.outcomes = rafcon_model::reserved_outcomes();
        for (id, name) in outcomes {
            let oid = OutcomeId(id);
            d.state.outcomes.insert(oid, Outcome { id: oid, name });
        }
        Ok(())
    }

    #[pyo3(signature = (library_path, library_name, version = None))]
    fn _set_library(
        &mut self,
        library_path: Option<String>,
        library_name: Option<String>,
        version: Option<String>,
    ) -> PyResult<()> {
        let d = self.detached_mut("a library reference")?;
        let (Some(lp), Some(ln)) = (library_path, library_name) else {
            return Err(value_error("LibraryState needs library_path and library_name"));
        };
        d.library = Some((lp, ln, version));
        Ok(())
    }

    #[getter]
    fn name(&self) -> PyResult<&str> {
        Ok(&self.model()?.name)
    }

    #[setter]
    fn set_name(&mut self, name: String) -> PyResult<()> {
        self.detached_mut("setting name")?.state.name = name;
        Ok(())
    }

    #[getter]
    fn state_id(&self) -> PyResult<&str> {
        Ok(self.model()?.id.as_str())
    }

    #[getter]
    fn description(&self) -> PyResult<Option<&str>> {
        Ok(self.model()?.effective_description())
    }

    #[getter]
    fn semantic_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.model()?.semantic_data, false)
    }

    /// Outcome id → `Outcome`.
    #[getter]
    fn outcomes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for o in self.model()?.outcomes.values() {
            d.set_item(o.id.0, outcome_object(py, o)?)?;
        }
        Ok(d)
    }

    #[getter]
    fn input_data_ports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ports_dict(py, &classes(py)?.input_port, &self.model()?.input_data_ports)
    }

    #[getter]
    fn output_data_ports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ports_dict(py, &classes(py)?.output_port, &self.model()?.output_data_ports)
    }

    /// The containing state; for the root the `StateMachine`; `None` for a state a script made.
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
            _ => Ok(None),
        }
    }

    #[getter]
    fn is_root_state(&self) -> bool {
        self.path().is_none_or(|p| p.len() == 1)
    }

    /// The outcome the state last finished with (spec 4.4; docs/scripts.md says when it is known).
    #[getter]
    fn final_outcome<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let o = match &self.bind {
            Binding::Running(r) => r.ctx.final_outcome(),
            Binding::Live(l) => l.r.final_outcome.clone(),
            _ => None,
        };
        o.map(|o| outcome_object(py, &o)).transpose()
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

    /// The inputs of this run (`inputs` itself in a script); a container's inputs of its current or last run.
    #[getter]
    fn input_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.bind {
            Binding::Running(r) => Ok(r.inputs.bind(py).clone()),
            Binding::Live(l) => match l.r.inputs() {
                Some(v) => values_dict(py, v.named_inputs(&l.r.state)),
                None => Ok(PyDict::new(py)),
            },
            _ => Ok(PyDict::new(py)),
        }
    }

    /// The outputs of this run (`outputs` itself in a script, unless the state has no output ports); a
    /// container's outputs once it finished, else its output defaults.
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
            _ => Ok(PyDict::new(py)),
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

    /// The folder the state was loaded from.
    #[getter]
    fn file_system_path(&self) -> Option<String> {
        let (ctx, path) = (self.ctx()?, self.path()?);
        ctx.state_folder(path).map(|p| p.display().to_string())
    }

    /// RAFCON's `StateExecutionStatus` name.
    fn _status(&self) -> &'static str {
        match &self.bind {
            Binding::Running(r) => r.ctx.status().name(),
            Binding::Live(l) => l.r.status().name(),
            _ => "INACTIVE",
        }
    }

    /// The path of state ids (or names) from the root, `appendix` added (RAFCON's `get_path`).
    #[pyo3(signature = (appendix = None, by_name = false))]
    fn get_path(&self, appendix: Option<&str>, by_name: bool) -> PyResult<String> {
        let mut path = match &self.bind {
            Binding::Running(r) if by_name => r.ctx.path_names(),
            Binding::Live(l) if by_name => l.ctx.names_of(&l.r.path),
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

    /// The `StateMachine` the state belongs to (`None` for a state a script made).
    fn get_state_machine<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        if slf.borrow().ctx().is_none() {
            return Ok(None);
        }
        let root = Self::root_object(slf)?;
        let m = slf.borrow().machine_object(slf.py(), root)?;
        Ok(Some(m))
    }

    #[pyo3(signature = (name, outcome_id = None))]
    fn add_outcome(&mut self, name: String, outcome_id: Option<i64>) -> PyResult<i64> {
        let d = self.detached_mut("add_outcome")?;
        if d.state.outcome_by_name(&name).is_some() {
            return Err(value_error(format!("an outcome named {name:?} exists already")));
        }
        let id = outcome_id.map(OutcomeId).unwrap_or_else(|| d.state.new_outcome_id());
        if d.state.outcomes.contains_key(&id) {
            return Err(value_error(format!("an outcome with id {} exists already", id.0)));
        }
        d.state.outcomes.insert(id, Outcome { id, name });
        Ok(id.0)
    }

    #[pyo3(signature = (name, data_type = None, default_value = None, data_port_id = None))]
    fn add_input_data_port(
        &mut self,
        name: String,
        data_type: Option<&Bound<'_, PyAny>>,
        default_value: Option<&Bound<'_, PyAny>>,
        data_port_id: Option<i64>,
    ) -> PyResult<i64> {
        self.add_port(true, name, data_type, default_value, data_port_id)
    }

    #[pyo3(signature = (name, data_type = None, default_value = None, data_port_id = None))]
    fn add_output_data_port(
        &mut self,
        name: String,
        data_type: Option<&Bound<'_, PyAny>>,
        default_value: Option<&Bound<'_, PyAny>>,
        data_port_id: Option<i64>,
    ) -> PyResult<i64> {
        self.add_port(false, name, data_type, default_value, data_port_id)
    }

    fn _get_script_text(&self) -> PyResult<Option<String>> {
        Ok(self.model()?.script().map(|s| s.to_string()))
    }

    fn _set_script_text(&mut self, text: String) -> PyResult<()> {
        let d = self.detached_mut("setting script_text")?;
        match &mut d.state.kind {
            StateKind::Execution { script } | StateKind::Decider { script } => {
                *script = Some(Arc::from(text.as_str()));
                Ok(())
            }
            _ => Err(PyAttributeError::new_err("only execution states have a script")),
        }
    }

    // ----------------------------------------------------------------------------------- containers

    /// The children by id, as they are now (edits included).
    fn _states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Binding::Detached(det) = &self.bind {
            if det.state.children().next().is_some() {
                return Err(container_only("children of a state a script made"));
            }
            return Ok(d);
        }
        let current = self.current("states")?;
        let (ctx, path) = self.live_container("states")?;
        for child in current.children() {
            if let Some(r) = ctx.state_ref(&path.child(&child.id)) {
                d.set_item(child.id.as_str(), live_object(py, ctx, r)?)?;
            }
        }
        Ok(d)
    }

    fn _start_state_id(&self) -> PyResult<Option<String>> {
        let state = match &self.bind {
            Binding::Detached(d) => Arc::new(d.state.clone()),
            _ => self.current("start_state_id")?,
        };
        Ok(state
            .container()
            .and_then(|c| c.start_transition())
            .map(|t| t.to_state.as_ref().unwrap_or(&state.id).as_str().to_string()))
    }

    fn _transitions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Binding::Detached(_) = &self.bind {
            return Ok(d);
        }
        let state = self.current("transitions")?;
        let cls = classes(py)?.transition.bind(py);
        for t in state.container().map(|c| c.transitions.values()).into_iter().flatten() {
            let to_state = t.to_state.as_ref().unwrap_or(&state.id);
            let args = (
                t.from_state.as_ref().map(|s| s.as_str()),
                t.from_outcome.map(|o| o.0),
                to_state.as_str(),
                t.to_outcome.map(|o| o.0),
                t.id.0,
            );
            d.set_item(t.id.0, cls.call1(args)?)?;
        }
        Ok(d)
    }

    fn _data_flows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Binding::Detached(_) = &self.bind {
            return Ok(d);
        }
        let state = self.current("data_flows")?;
        let cls = classes(py)?.data_flow.bind(py);
        for f in state.container().map(|c| c.data_flows.values()).into_iter().flatten() {
            let args = (f.from_state.as_str(), f.from_key.0, f.to_state.as_str(), f.to_key.0, f.id.0);
            d.set_item(f.id.0, cls.call1(args)?)?;
        }
        Ok(d)
    }

    fn _scoped_variables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cls = &classes(py)?.scoped_variable;
        match &self.bind {
            Binding::Detached(d) => match d.state.scoped_variables() {
                Some(v) => ports_dict(py, cls, v),
                None => Ok(PyDict::new(py)),
            },
            _ => match self.current("scoped_variables")?.scoped_variables() {
                Some(v) => ports_dict(py, cls, v),
                None => Ok(PyDict::new(py)),
            },
        }
    }

    /// `str(port id) + state id` → `ScopedData`, as the container's scoped data is now.
    fn _scoped_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Binding::Detached(_) = &self.bind {
            return Ok(d);
        }
        let (ctx, path) = self.live_container("scoped_data")?;
        let Some(table) = ctx.scoped_data(path) else { return Ok(d) };
        let state = self.current("scoped_data")?;
        let cls = classes(py)?.scoped_data.bind(py);
        for ((owner, port), entry) in table.entries() {
            let (name, kind) = if owner == state.id {
                match state.port(port) {
                    Some((k, p)) => (p.name.clone(), k),
                    None => continue,
                }
            } else {
                match state.child(&owner).and_then(|c| c.output_data_ports.get(&port)) {
                    Some(p) => (p.name.clone(), rafcon_model::PortKind::Output),
                    None => continue,
                }
            };
            let port_cls = match kind {
                rafcon_model::PortKind::Input => &classes(py)?.input_port,
                rafcon_model::PortKind::Output => &classes(py)?.output_port,
                _ => &classes(py)?.scoped_variable,
            };
            let value = to_py(py, &entry.value, false)?;
            let value_type = value.get_type();
            let item = cls.call1((name, value, value_type, owner.as_str(), port_cls.bind(py)))?;
            d.set_item(format!("{}{}", port.0, owner.as_str()), item)?;
        }
        Ok(d)
    }

    /// Adds a state made with RAFCON's classes and returns its id.
    fn _add_state(&self, py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<String> {
        let new = self.new_state(py, state)?;
        match self.edit(py, "add_state", |p| Edit::AddState { parent: p.clone(), state: Box::new(new), index: None })? {
            Edit::AddState { state, .. } => Ok(state.id.as_str().to_string()),
            _ => Err(value_error("add_state: unexpected result")),
        }
    }

    fn _remove_state(&self, py: Python<'_>, state_id: &str) -> PyResult<()> {
        self.edit(py, "remove_state", |p| Edit::RemoveState { path: p.child(&StateId::new(state_id)) }).map(|_| ())
    }

    /// Adds a transition; `from_state_id`/`from_outcome` None make it the start transition, `to_state_id`
    /// None (or this container's id) leads to this container's outcome `to_outcome`.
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

    fn _remove_transition(&self, py: Python<'_>, transition_id: i64) -> PyResult<()> {
        let id = rafcon_model::TransitionId(transition_id);
        self.edit(py, "remove_transition", |p| Edit::RemoveTransition { container: p.clone(), id }).map(|_| ())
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

    fn _remove_data_flow(&self, py: Python<'_>, data_flow_id: i64) -> PyResult<()> {
        let id = rafcon_model::DataFlowId(data_flow_id);
        self.edit(py, "remove_data_flow", |p| Edit::RemoveDataFlow { container: p.clone(), id }).map(|_| ())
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
                out.append((b.state_id.as_str(), b.name.as_str(), outcome_object(py, &b.outcome)?, error))?;
            }
        }
        Ok(out)
    }

    // ----------------------------------------------------------------------------------- library

    /// (library_path, library_name, version).
    fn _library(&self) -> PyResult<(Option<String>, Option<String>, Option<String>)> {
        if let Binding::Detached(d) = &self.bind {
            return Ok(match &d.library {
                Some((p, n, v)) => (Some(p.clone()), Some(n.clone()), v.clone()),
                None => (None, None, None),
            });
        }
        Ok(match self.model()?.library() {
            Some(l) => (Some(l.library_path.clone()), Some(l.library_name.clone()), l.version.clone()),
            None => (None, None, None),
        })
    }

    /// The library's root state as it runs inside this library state.
    fn _state_copy<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Binding::Live(l) = &self.bind else { return Ok(None) };
        let Some(content) = l.r.state.library().and_then(|lib| lib.content.clone()) else { return Ok(None) };
        match l.ctx.state_ref(&l.r.path.child(&content.id)) {
            Some(r) => Ok(Some(live_object(py, &l.ctx, r)?)),
            None => Ok(None),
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

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        if let Binding::Running(r) = &self.bind {
            visit.call(&r.inputs)?;
            visit.call(&r.outputs)?;
            if let Some(p) = r.parent.get() {
                visit.call(p)?;
            }
            if let Some(l) = r.logger.get() {
                visit.call(l)?;
            }
        }
        Ok(())
    }

    fn __clear__(&mut self) {
        self.bind = Binding::Empty;
    }
}

impl StateCore {
    fn add_port(
        &mut self,
        input: bool,
        name: String,
        data_type: Option<&Bound<'_, PyAny>>,
        default_value: Option<&Bound<'_, PyAny>>,
        data_port_id: Option<i64>,
    ) -> PyResult<i64> {
        let data_type = data_type_of(data_type)?;
        let default = default_value.map(from_py).unwrap_or(rafcon_model::Value::None);
        let d = self.detached_mut(if input { "add_input_data_port" } else { "add_output_data_port" })?;
        let ports = if input { &d.state.input_data_ports } else { &d.state.output_data_ports };
        if ports.values().any(|p| p.name == name) {
            return Err(value_error(format!("a data port named {name:?} exists already")));
        }
        let id = data_port_id.map(DataPortId).unwrap_or_else(|| d.state.new_port_id());
        if d.state.port(id).is_some() {
            return Err(value_error(format!("a data port with id {} exists already", id.0)));
        }
        let port = DataPort { id, name, data_type, default_value: default };
        let ports = if input { &mut d.state.input_data_ports } else { &mut d.state.output_data_ports };
        ports.insert(id, port);
        Ok(id.0)
    }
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
