//! A state machine held for Python (`Doc`): the model a program builds, loads, edits, saves and runs, and the
//! registry of the Python state objects that stand for its states.
//!
//! Every state object made outside a running script is bound to a place in a `Doc` ([`Loc`]: the doc and the
//! state path). A new state (`ExecutionState("a")`) is the root of a doc of its own; adding it to a container
//! moves its tree into the container's doc and rebinds its objects there, so `a` stays the object of that
//! state, as in RAFCON. The registry keeps one object per state path (the same object every time it is asked
//! for) and is rewritten when states move (added, removed, grouped, ungrouped, given another id).
//!
//! Edits go through [`DocInner::edit`]: the model's `apply` and its rules. Edits that add to or change one
//! element of a container (a state, a transition, a data flow; the outcomes, ports, name or script of a child)
//! are checked on a *view* of the container holding only what the edit touches (the states it names, the
//! transitions from the same outcome, the data flows between the same ports, found through a per-container
//! index), then applied in place: building a container of 10,000 states costs the same per state as one of
//! ten. Every other edit is checked on the whole scope as the model always does.

use pyo3::prelude::*;
use pyo3::{PyTraverseError, PyVisit};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{
    Applied, DataFlowId, DataPortId, Edit, EditError, EditHistory, OutcomeId, PortKind, State, StateId, StateKind,
    StateMachine, StatePath, StateType, TransitionId, apply, apply_unchecked,
};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// Where a state object's state is: its doc and its path there.
pub struct Loc {
    pub doc: Py<Doc>,
    pub path: StatePath,
}

/// A state object's place, shared with the doc's registry so that moves rebind it.
pub type LocRef = Arc<Mutex<Loc>>;

pub fn lock_loc(l: &LocRef) -> MutexGuard<'_, Loc> {
    l.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A state machine held for Python.
#[pyclass(module = "rafcon_rs._native", name = "Doc", frozen)]
pub struct Doc {
    inner: Mutex<DocInner>,
}

impl Doc {
    pub fn lock(&self) -> MutexGuard<'_, DocInner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A new doc holding `sm`.
    pub fn new(py: Python<'_>, sm: StateMachine) -> PyResult<Py<Doc>> {
        Py::new(py, Doc { inner: Mutex::new(DocInner::new(sm)) })
    }
}

#[pymethods]
impl Doc {
    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        // A doc in use by another thread is not collected now.
        let Ok(d) = self.inner.try_lock() else { return Ok(()) };
        for (obj, _) in d.objects.values() {
            visit.call(obj)?;
        }
        if let Some(m) = &d.machine {
            visit.call(m)?;
        }
        Ok(())
    }

    fn __clear__(&self) {
        if let Ok(mut d) = self.inner.try_lock() {
            d.objects.clear();
            d.machine = None;
        }
    }
}

/// The contents of a [`Doc`].
pub struct DocInner {
    pub sm: StateMachine,
    /// The Python object of each state asked for (a `StateCore`, state.rs), by path, with its place.
    objects: BTreeMap<StatePath, (Py<PyAny>, LocRef)>,
    /// Per container (by path): its transitions and data flows by what they connect, for the checks of
    /// single-element edits. Made when first needed; dropped by every edit checked on the whole scope.
    indices: FxHashMap<StatePath, ContainerIndex>,
    /// Applied edits with their inverses (undo) and undone ones (redo), when kept.
    history: EditHistory,
    pub keep_history: bool,
    /// The folder each state was loaded from or saved to (script files, breakpoints).
    pub folders: HashMap<StatePath, PathBuf>,
    /// The machine's folder (RAFCON's `file_system_path`).
    pub file_system_path: Option<PathBuf>,
    /// The `StateMachine` object whose root this doc's root is, if any.
    pub machine: Option<Py<PyAny>>,
    /// What the last run left on the states (final outcomes, inputs, outputs), if the doc ran.
    pub run: Option<Arc<crate::view::RunView>>,
    /// Changed since loaded or saved (RAFCON's `marked_dirty`).
    pub dirty: bool,
    /// The loader it was loaded with (its library roots resolve library states made later).
    pub loader: Option<Arc<rafcon_format::Loader>>,
    /// What loading the files found (missing libraries, unreadable files): part of `validate`.
    pub file_diagnostics: Vec<rafcon_model::Diagnostic>,
    /// The RAFCON config it was loaded with, if one was given.
    pub config: Option<rafcon_format::Config>,
}

impl DocInner {
    fn new(sm: StateMachine) -> DocInner {
        DocInner {
            sm,
            objects: BTreeMap::new(),
            indices: FxHashMap::default(),
            history: EditHistory::new(),
            keep_history: false,
            folders: HashMap::new(),
            file_system_path: None,
            machine: None,
            run: None,
            dirty: true,
            loader: None,
            file_diagnostics: Vec::new(),
            config: None,
        }
    }

    pub fn root_path(&self) -> StatePath {
        self.sm.root_path()
    }

    /// The registered object at `path`.
    pub fn object_at(&self, py: Python<'_>, path: &StatePath) -> Option<Py<PyAny>> {
        self.objects.get(path).map(|(o, _)| o.clone_ref(py))
    }

    pub fn register(&mut self, path: StatePath, obj: Py<PyAny>, loc: LocRef) {
        self.objects.insert(path, (obj, loc));
    }

    /// Takes the registered objects at `from` and below, for moving them.
    pub fn take_objects(&mut self, from: &StatePath) -> Vec<(StatePath, Py<PyAny>, LocRef)> {
        let keys: Vec<StatePath> = self
            .objects
            .range(from.clone()..)
            .take_while(|(p, _)| from.is_prefix_of(p))
            .map(|(p, _)| p.clone())
            .collect();
        keys.into_iter().filter_map(|k| self.objects.remove(&k).map(|(o, l)| (k, o, l))).collect()
    }

    /// Applies an edit with the model's rules (see the module documentation); `record`: keep it for undo.
    pub fn edit(&mut self, edit: Edit) -> Result<Applied, EditError> {
        let applied = match self.fast(&edit) {
            Some(plan) => self.apply_fast(plan, edit)?,
            None => {
                let applied = apply(&mut self.sm, edit)?;
                self.indices.clear();
                applied
            }
        };
        self.dirty = true;
        if self.keep_history {
            self.history.record(applied.clone());
        }
        Ok(applied)
    }

    /// Applies an edit without the model's rules (as the loader builds a machine from its files); not kept
    /// for undo.
    pub fn edit_unchecked(&mut self, edit: Edit) -> Result<Edit, EditError> {
        let applied = apply_unchecked(&mut self.sm, edit)?;
        self.indices.clear();
        self.dirty = true;
        Ok(applied)
    }

    /// Undoes the newest kept edit; `Ok(None)` if there is none.
    pub fn undo(&mut self) -> Result<Option<Edit>, EditError> {
        let undone = self.history.undo(&mut self.sm)?.map(|a| a.edit.clone());
        self.changed_by_history(undone.is_some());
        Ok(undone)
    }

    /// Re-applies the newest undone edit; `Ok(None)` if there is none.
    pub fn redo(&mut self) -> Result<Option<Edit>, EditError> {
        let redone = self.history.redo(&mut self.sm)?.map(|a| a.edit.clone());
        self.changed_by_history(redone.is_some());
        Ok(redone)
    }

    fn changed_by_history(&mut self, changed: bool) {
        if changed {
            self.indices.clear();
            self.dirty = true;
        }
    }

    pub fn can_undo(&self) -> bool {
        self.history.can_undo()
    }

    pub fn can_redo(&self) -> bool {
        self.history.can_redo()
    }

    /// Forgets the kept edits (after a load or when history keeping is switched off).
    pub fn clear_history(&mut self) {
        self.history.clear();
    }

    // ------------------------------------------------------------------------------ single-element edits

    /// How to check `edit` on a view of its container, if it is a single-element edit.
    fn fast(&self, edit: &Edit) -> Option<Plan> {
        let child_edit = |path: &StatePath| -> Option<Plan> {
            let container = path.parent()?;
            let child = path.last()?.clone();
            // Edits inside library contents are refused by the model; the whole check says so.
            self.sm.state(&container).ok()?.container()?;
            Some(Plan { container, states: vec![child.clone()], touches: Touch::State(child) })
        };
        match edit {
            Edit::AddState { parent, state, .. } => {
                let p = self.sm.state(parent).ok()?;
                let c = p.container()?;
                // A clashing id gets a new random one: the whole check handles that.
                if state.id == p.id || c.states.contains_key(&state.id) || state.id.is_decider() {
                    return None;
                }
                Some(Plan { container: parent.clone(), states: vec![], touches: Touch::State(state.id.clone()) })
            }
            Edit::AddTransition { container, from_state, from_outcome, to_state, .. } => {
                let s = self.sm.state(container).ok()?;
                s.container()?;
                let (from_state, from_outcome) =
                    rafcon_model::edit::normalize_start(&s.id, from_state.clone(), *from_outcome);
                let mut states: Vec<StateId> = Vec::new();
                if let Some(f) = &from_state {
                    states.push(f.clone());
                }
                states.push(to_state.clone());
                Some(Plan { container: container.clone(), states, touches: Touch::Source(from_state, from_outcome) })
            }
            Edit::AddDataFlow { container, from_state, from_key, to_state, to_key, .. } => {
                self.sm.state(container).ok()?.container()?;
                Some(Plan {
                    container: container.clone(),
                    states: vec![from_state.clone(), to_state.clone()],
                    touches: Touch::Flow(from_state.clone(), *from_key, to_state.clone(), *to_key),
                })
            }
            Edit::AddOutcome { path, .. }
            | Edit::RenameOutcome { path, .. }
            | Edit::SetName { path, .. }
            | Edit::SetDescription { path, .. }
            | Edit::SetScript { path, .. }
            | Edit::SetSemanticData { path, .. }
            | Edit::SetMeta { path, .. }
            | Edit::SetRuntimeValue { path, .. } => child_edit(path),
            Edit::AddPort { path, kind, .. }
            | Edit::RenamePort { path, kind, .. }
            | Edit::SetPortType { path, kind, .. }
            | Edit::SetPortDefault { path, kind, .. }
                if *kind != PortKind::Scoped =>
            {
                child_edit(path)
            }
            _ => None,
        }
    }

    fn apply_fast(&mut self, plan: Plan, edit: Edit) -> Result<Applied, EditError> {
        let cpath = plan.container.clone();
        // The ids the whole container decides.
        let edit = {
            let c = self.sm.state(&cpath)?.container().ok_or_else(|| EditError::Refused("not a container".into()))?;
            match edit {
                Edit::AddTransition { container, id: None, from_state, from_outcome, to_state, to_outcome } => {
                    Edit::AddTransition {
                        container,
                        id: Some(c.new_transition_id()),
                        from_state,
                        from_outcome,
                        to_state,
                        to_outcome,
                    }
                }
                Edit::AddDataFlow { container, id: None, from_state, from_key, to_state, to_key } => {
                    Edit::AddDataFlow {
                        container,
                        id: Some(c.new_data_flow_id()),
                        from_state,
                        from_key,
                        to_state,
                        to_key,
                    }
                }
                Edit::AddState { parent, state, index } => {
                    let index = Some(index.unwrap_or(c.states.len()).min(c.states.len()));
                    Edit::AddState { parent, state, index }
                }
                e => e,
            }
        };
        // An id given for a new element that is taken: the whole check says why.
        {
            let c = self.sm.state(&cpath)?.container().ok_or_else(|| EditError::Refused("not a container".into()))?;
            let taken = match &edit {
                Edit::AddTransition { id: Some(id), .. } => c.transitions.contains_key(id),
                Edit::AddDataFlow { id: Some(id), .. } => c.data_flows.contains_key(id),
                _ => false,
            };
            if taken {
                let applied = apply(&mut self.sm, edit)?;
                self.indices.clear();
                return Ok(applied);
            }
        }
        let inverse = self.inverse_of(&edit)?;
        let (view, view_root) = self.view(&plan)?;
        let mut view_sm = StateMachine::new(view);
        let view_edit = rebase(&edit, &cpath, &view_root);
        let applied_view = apply(&mut view_sm, view_edit)?;
        let mut real = rebase(&applied_view.edit, &view_root, &cpath);
        // The position among the container's children is the whole container's, not the view's.
        if let (Edit::AddState { index, .. }, Edit::AddState { index: wanted, .. }) = (&mut real, &edit) {
            *index = *wanted;
        }
        let normalized = match real {
            // Checked on the view (which holds the transitions from the same outcome and the start transition):
            // inserted directly, without the in-place edit's scans of every transition of the container.
            Edit::AddTransition { container, id: Some(id), from_state, from_outcome, to_state, to_outcome } => {
                let c = self
                    .sm
                    .state_mut(&cpath)?
                    .container_mut()
                    .ok_or_else(|| EditError::Refused("not a container".into()))?;
                let t = rafcon_model::Transition {
                    id,
                    from_state: from_state.clone(),
                    from_outcome,
                    to_state: Some(to_state.clone()),
                    to_outcome,
                };
                c.transitions.insert(id, t);
                Edit::AddTransition { container, id: Some(id), from_state, from_outcome, to_state, to_outcome }
            }
            real => apply_unchecked(&mut self.sm, real)?,
        };
        self.note_in_index(&cpath, &normalized);
        Ok(Applied { edit: normalized, inverse, scope: Some(cpath) })
    }

    /// The element-level inverse of a single-element edit (taken before it is applied).
    fn inverse_of(&self, edit: &Edit) -> Result<Edit, EditError> {
        let state = |p: &StatePath| self.sm.state(p).map(|s| s.as_ref());
        Ok(match edit {
            Edit::AddState { parent, state, .. } => Edit::RemoveState { path: parent.child(&state.id) },
            Edit::AddTransition { container, id: Some(id), .. } => {
                Edit::RemoveTransition { container: container.clone(), id: *id }
            }
            Edit::AddDataFlow { container, id: Some(id), .. } => {
                Edit::RemoveDataFlow { container: container.clone(), id: *id }
            }
            Edit::AddOutcome { path, id, .. } => {
                let s = state(path)?;
                Edit::RemoveOutcome { path: path.clone(), id: id.unwrap_or_else(|| s.new_outcome_id()) }
            }
            Edit::AddPort { path, kind, id, .. } => {
                let s = state(path)?;
                Edit::RemovePort { path: path.clone(), kind: *kind, id: id.unwrap_or_else(|| s.new_port_id()) }
            }
            // Anything else: the state as it was.
            e => {
                let p = match e {
                    Edit::RenameOutcome { path, .. }
                    | Edit::SetName { path, .. }
                    | Edit::SetDescription { path, .. }
                    | Edit::SetScript { path, .. }
                    | Edit::SetSemanticData { path, .. }
                    | Edit::SetMeta { path, .. }
                    | Edit::SetRuntimeValue { path, .. }
                    | Edit::RenamePort { path, .. }
                    | Edit::SetPortType { path, .. }
                    | Edit::SetPortDefault { path, .. } => path.clone(),
                    _ => return Err(EditError::Refused("no single-element inverse".into())),
                };
                let s = self.sm.state(&p)?.clone();
                Edit::ReplaceState { path: p, state: s }
            }
        })
    }

    /// The container of `plan` holding only what the edit touches, and the view's root path.
    fn view(&mut self, plan: &Plan) -> Result<(State, StatePath), EditError> {
        if !self.indices.contains_key(&plan.container) {
            let s = self.sm.state(&plan.container)?;
            let index = ContainerIndex::of(s);
            self.indices.insert(plan.container.clone(), index);
        }
        let s = self.sm.state(&plan.container)?.clone();
        let c = s.container().ok_or_else(|| EditError::Refused("not a container".into()))?;
        let index = &self.indices[&plan.container];
        let mut view_c = rafcon_model::Container { scoped_variables: c.scoped_variables.clone(), ..Default::default() };
        let mut transitions: Vec<TransitionId> = Vec::new();
        let mut flows: Vec<DataFlowId> = Vec::new();
        match &plan.touches {
            Touch::State(id) => {
                for e in index.by_state.get(id).into_iter().flatten() {
                    match e {
                        Element::Transition(t) => transitions.push(*t),
                        Element::DataFlow(f) => flows.push(*f),
                    }
                }
            }
            Touch::Source(from, outcome) => {
                transitions.extend(index.by_source.get(&(from.clone(), *outcome)).into_iter().flatten().copied());
                transitions.extend(index.by_source.get(&(None, None)).into_iter().flatten().copied());
            }
            Touch::Flow(a, ak, b, bk) => {
                flows.extend(index.flows.get(&(a.clone(), *ak, b.clone(), *bk)).into_iter().flatten().copied());
            }
        }
        let mut states: Vec<StateId> = plan.states.clone();
        if let Touch::State(id) = &plan.touches {
            states.push(id.clone());
        }
        for t in &transitions {
            if let Some(t) = c.transitions.get(t) {
                view_c.transitions.insert(t.id, t.clone());
                states.extend(t.from_state.iter().cloned());
                states.extend(t.to_state.iter().cloned());
            }
        }
        for f in &flows {
            if let Some(f) = c.data_flows.get(f) {
                view_c.data_flows.insert(f.id, f.clone());
                states.push(f.from_state.clone());
                states.push(f.to_state.clone());
            }
        }
        if s.state_type() == StateType::BarrierConcurrency {
            states.push(StateId::decider());
        }
        for id in states {
            if let Some(child) = c.states.get(&id) {
                view_c.states.entry(id).or_insert_with(|| child.clone());
            }
        }
        // Everything of the container but its children and connections (meta data plays no part in the rules).
        let view = State {
            id: s.id.clone(),
            name: s.name.clone(),
            description: s.description.clone(),
            outcomes: s.outcomes.clone(),
            input_data_ports: s.input_data_ports.clone(),
            output_data_ports: s.output_data_ports.clone(),
            semantic_data: rafcon_model::Value::None,
            meta: rafcon_model::Value::None,
            kind: match s.state_type() {
                StateType::Hierarchy => StateKind::Hierarchy(view_c),
                StateType::PreemptiveConcurrency => StateKind::PreemptiveConcurrency(view_c),
                _ => StateKind::BarrierConcurrency(view_c),
            },
        };
        Ok((view, StatePath::root(s.id.clone())))
    }

    /// Keeps the container's index current after a single-element edit.
    fn note_in_index(&mut self, cpath: &StatePath, edit: &Edit) {
        let own = match self.sm.state(cpath) {
            Ok(s) => s.id.clone(),
            Err(_) => return,
        };
        let barrier = self.sm.state(cpath).is_ok_and(|s| s.state_type() == StateType::BarrierConcurrency);
        let Some(index) = self.indices.get_mut(cpath) else { return };
        match edit {
            Edit::AddTransition { id: Some(id), from_state, from_outcome, to_state, .. } => {
                let (from_state, from_outcome) =
                    rafcon_model::edit::normalize_start(&own, from_state.clone(), *from_outcome);
                index.add_transition(*id, from_state, from_outcome, Some(to_state.clone()));
            }
            Edit::AddDataFlow { id: Some(id), from_state, from_key, to_state, to_key, .. } => {
                index.add_flow(*id, from_state.clone(), *from_key, to_state.clone(), *to_key);
            }
            // A child added to a barrier state got transitions to the decider.
            Edit::AddState { .. } if barrier => {
                self.indices.remove(cpath);
            }
            _ => {}
        }
    }
}

/// What a single-element edit must be checked against.
struct Plan {
    container: StatePath,
    /// Children the edit names.
    states: Vec<StateId>,
    touches: Touch,
}

enum Touch {
    /// A child (new or changed): every element that refers to it.
    State(StateId),
    /// A new transition from this outcome: the transitions from it and the start transition.
    Source(Option<StateId>, Option<OutcomeId>),
    /// A new data flow between these ports: the data flows between them.
    Flow(StateId, DataPortId, StateId, DataPortId),
}

#[derive(Clone, Copy)]
enum Element {
    Transition(TransitionId),
    DataFlow(DataFlowId),
}

/// A container's transitions and data flows by what they connect.
#[derive(Default)]
struct ContainerIndex {
    by_source: FxHashMap<(Option<StateId>, Option<OutcomeId>), Vec<TransitionId>>,
    by_state: FxHashMap<StateId, Vec<Element>>,
    flows: FxHashMap<(StateId, DataPortId, StateId, DataPortId), Vec<DataFlowId>>,
}

impl ContainerIndex {
    fn of(s: &State) -> ContainerIndex {
        let mut index = ContainerIndex::default();
        if let Some(c) = s.container() {
            for t in c.transitions.values() {
                index.add_transition(t.id, t.from_state.clone(), t.from_outcome, t.to_state.clone());
            }
            for f in c.data_flows.values() {
                index.add_flow(f.id, f.from_state.clone(), f.from_key, f.to_state.clone(), f.to_key);
            }
        }
        index
    }

    fn add_transition(
        &mut self,
        id: TransitionId,
        from: Option<StateId>,
        outcome: Option<OutcomeId>,
        to: Option<StateId>,
    ) {
        self.by_source.entry((from.clone(), outcome)).or_default().push(id);
        for s in from.into_iter().chain(to) {
            self.by_state.entry(s).or_default().push(Element::Transition(id));
        }
    }

    fn add_flow(&mut self, id: DataFlowId, from: StateId, from_key: DataPortId, to: StateId, to_key: DataPortId) {
        self.flows.entry((from.clone(), from_key, to.clone(), to_key)).or_default().push(id);
        self.by_state.entry(from.clone()).or_default().push(Element::DataFlow(id));
        if to != from {
            self.by_state.entry(to).or_default().push(Element::DataFlow(id));
        }
    }
}

/// `p` with the prefix `from` replaced by `to` (unchanged if `from` is no prefix).
pub fn rebase_path(p: &StatePath, from: &StatePath, to: &StatePath) -> StatePath {
    if !from.is_prefix_of(p) {
        return p.clone();
    }
    let mut ids = to.ids().to_vec();
    ids.extend_from_slice(&p.ids()[from.len()..]);
    StatePath(ids)
}

/// A single-element edit with its paths moved from under `from` to under `to`.
fn rebase(edit: &Edit, from: &StatePath, to: &StatePath) -> Edit {
    let r = |p: &StatePath| rebase_path(p, from, to);
    let mut e = edit.clone();
    match &mut e {
        Edit::AddState { parent, .. } => *parent = r(parent),
        Edit::AddTransition { container, .. } | Edit::AddDataFlow { container, .. } => *container = r(container),
        Edit::AddOutcome { path, .. }
        | Edit::RenameOutcome { path, .. }
        | Edit::SetName { path, .. }
        | Edit::SetDescription { path, .. }
        | Edit::SetScript { path, .. }
        | Edit::SetSemanticData { path, .. }
        | Edit::SetMeta { path, .. }
        | Edit::SetRuntimeValue { path, .. }
        | Edit::AddPort { path, .. }
        | Edit::RenamePort { path, .. }
        | Edit::SetPortType { path, .. }
        | Edit::SetPortDefault { path, .. } => *path = r(path),
        _ => {}
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::Value;

    fn machine_with_children(n: usize) -> (StateMachine, Vec<StateId>) {
        let mut sm = StateMachine::new(State::new(StateType::Hierarchy, "root"));
        let root = sm.root_path();
        let mut ids = Vec::new();
        for i in 0..n {
            let s = State::new(StateType::Execution, format!("s{i}"));
            ids.push(s.id.clone());
            apply(&mut sm, Edit::AddState { parent: root.clone(), state: Box::new(s), index: None }).unwrap();
        }
        (sm, ids)
    }

    fn doc(sm: StateMachine) -> DocInner {
        DocInner::new(sm)
    }

    #[test]
    fn a_transition_from_an_outcome_that_has_one_is_refused_as_the_whole_check_refuses_it() {
        let (sm, ids) = machine_with_children(3);
        let root = sm.root_path();
        let mut whole = sm.clone();
        let mut d = doc(sm);
        let t = |from: &StateId, to: &StateId| Edit::AddTransition {
            container: root.clone(),
            id: None,
            from_state: Some(from.clone()),
            from_outcome: Some(OutcomeId(0)),
            to_state: to.clone(),
            to_outcome: None,
        };
        d.edit(t(&ids[0], &ids[1])).unwrap();
        apply(&mut whole, t(&ids[0], &ids[1])).unwrap();
        let fast = d.edit(t(&ids[0], &ids[2])).unwrap_err();
        let slow = apply(&mut whole, t(&ids[0], &ids[2])).unwrap_err();
        assert_eq!(fast, slow);
        assert_eq!(d.sm, whole);
    }

    #[test]
    fn single_element_edits_leave_the_machine_as_the_whole_check_does() {
        let (sm, ids) = machine_with_children(4);
        let root = sm.root_path();
        let mut whole = sm.clone();
        let mut d = doc(sm);
        let edits = vec![
            Edit::AddTransition {
                container: root.clone(),
                id: None,
                from_state: None,
                from_outcome: None,
                to_state: ids[0].clone(),
                to_outcome: None,
            },
            // a second start transition
            Edit::AddTransition {
                container: root.clone(),
                id: None,
                from_state: None,
                from_outcome: None,
                to_state: ids[1].clone(),
                to_outcome: None,
            },
            Edit::AddPort {
                path: root.child(&ids[0]),
                kind: PortKind::Output,
                id: None,
                name: "y".into(),
                data_type: rafcon_model::DataType::new("int"),
                default_value: Value::Int(0),
            },
            Edit::AddPort {
                path: root.child(&ids[1]),
                kind: PortKind::Input,
                id: None,
                name: "x".into(),
                data_type: rafcon_model::DataType::new("str"),
                default_value: Value::None,
            },
            Edit::AddDataFlow {
                container: root.clone(),
                id: None,
                from_state: ids[0].clone(),
                from_key: DataPortId(0),
                to_state: ids[1].clone(),
                to_key: DataPortId(0),
            },
            Edit::AddDataFlow {
                container: root.clone(),
                id: None,
                from_state: ids[0].clone(),
                from_key: DataPortId(0),
                to_state: ids[1].clone(),
                to_key: DataPortId(7),
            },
            Edit::AddOutcome { path: root.child(&ids[2]), id: None, name: "aborted".into() },
            Edit::AddOutcome { path: root.child(&ids[2]), id: None, name: "again".into() },
            Edit::SetName { path: root.child(&ids[3]), name: "".into() },
            Edit::SetName { path: root.child(&ids[3]), name: "renamed".into() },
            Edit::AddTransition {
                container: root.clone(),
                id: None,
                from_state: Some(ids[2].clone()),
                from_outcome: Some(OutcomeId(9)),
                to_state: ids[3].clone(),
                to_outcome: None,
            },
        ];
        for e in edits {
            let fast = d.edit(e.clone()).map(|a| a.edit);
            let slow = apply(&mut whole, e).map(|a| a.edit);
            assert_eq!(fast, slow);
            assert_eq!(d.sm, whole);
        }
    }

    #[test]
    fn undo_takes_back_single_element_edits_exactly() {
        let (sm, ids) = machine_with_children(2);
        let before = sm.clone();
        let root = sm.root_path();
        let mut d = doc(sm);
        d.keep_history = true;
        d.edit(Edit::AddTransition {
            container: root.clone(),
            id: None,
            from_state: Some(ids[0].clone()),
            from_outcome: Some(OutcomeId(0)),
            to_state: ids[1].clone(),
            to_outcome: None,
        })
        .unwrap();
        d.edit(Edit::AddOutcome { path: root.child(&ids[1]), id: None, name: "more".into() }).unwrap();
        let s = State::new(StateType::Execution, "new");
        d.edit(Edit::AddState { parent: root.clone(), state: Box::new(s), index: None }).unwrap();
        while d.undo().unwrap().is_some() {}
        assert_eq!(d.sm, before);
    }
}
