//! The closed set of [`Edit`]s: the only way to change a machine.
//!
//! Every edit is applied to the state at its *scope* (the smallest state whose subtree it changes), then the
//! scope is re-checked against the rules of spec section 3. An edit that introduces a violation is undone
//! and rejected with the reason; the model is then exactly as before. An applied edit answers with its
//! normalised form (ids it assigned filled in, so that re-applying it is deterministic) and its inverse: a
//! [`Edit::ReplaceState`] holding the scope as it was. Because the machine's states are shared (`Arc`), that
//! snapshot costs one reference count.

mod group;
mod history;

pub use history::EditHistory;

use crate::diagnostic::Diagnostic;
use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
use crate::machine::{PathError, StateMachine};
use crate::rules;
use crate::state::{
    Container, DataFlow, DataPort, LibraryState, Outcome, PortKind, State, StateKind, StateType, Transition,
    reserved_outcomes,
};
use crate::value::{DataType, Key, Value, convert_default};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One change to a state machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub enum Edit {
    /// Adds a child to the container at `parent`, at `index` in child order (default: last). A clashing id
    /// is replaced by a new random one (RAFCON compat, spec 3.1). In a barrier state, each non-negative
    /// outcome of the new child gets a transition to the decider.
    AddState {
        parent: StatePath,
        state: Box<State>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        index: Option<usize>,
    },
    /// Removes a state with every transition and data flow of its parent that refers to it.
    RemoveState {
        path: StatePath,
    },
    /// Replaces a state (and its subtree) as a whole; the inverse of every edit.
    ReplaceState {
        path: StatePath,
        state: Arc<State>,
    },
    SetName {
        path: StatePath,
        name: String,
    },
    SetDescription {
        path: StatePath,
        description: Option<String>,
    },
    /// The `script.py` source of an execution or decider state.
    SetScript {
        path: StatePath,
        script: Option<String>,
    },
    SetSemanticData {
        path: StatePath,
        data: Value,
    },
    /// The state's `meta_data.json` content (GUI layout), replaced as a whole.
    SetMeta {
        path: StatePath,
        #[serde(deserialize_with = "crate::value::deserialize_meta")]
        meta: Value,
    },
    /// `sm_meta_data.json` of the machine.
    SetMachineMeta {
        #[serde(deserialize_with = "crate::value::deserialize_meta")]
        meta: Value,
    },
    AddOutcome {
        path: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<OutcomeId>,
        name: String,
    },
    /// Removes an outcome, the parent's transition leaving through it and (containers) the internal
    /// transitions ending in it.
    RemoveOutcome {
        path: StatePath,
        id: OutcomeId,
    },
    RenameOutcome {
        path: StatePath,
        id: OutcomeId,
        name: String,
    },
    AddPort {
        path: StatePath,
        kind: PortKind,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<DataPortId>,
        name: String,
        data_type: DataType,
        #[serde(default)]
        default_value: Value,
    },
    /// Removes a port or scoped variable and every data flow using it.
    RemovePort {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
    },
    RenamePort {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        name: String,
    },
    /// Changes a port's type; the default is kept if it still fits, converted between int and float, or
    /// reset to `None` (RAFCON compat), unless a new default is given.
    SetPortType {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        data_type: DataType,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        default_value: Option<Value>,
    },
    /// Sets a default value; a string is converted to the port type as RAFCON does (spec 1.4).
    SetPortDefault {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        default_value: Value,
    },
    AddTransition {
        container: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<TransitionId>,
        from_state: Option<StateId>,
        from_outcome: Option<OutcomeId>,
        to_state: StateId,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        to_outcome: Option<OutcomeId>,
    },
    RemoveTransition {
        container: StatePath,
        id: TransitionId,
    },
    /// Rewires an existing transition (all four ends are given).
    ModifyTransition {
        container: StatePath,
        id: TransitionId,
        from_state: Option<StateId>,
        from_outcome: Option<OutcomeId>,
        to_state: StateId,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        to_outcome: Option<OutcomeId>,
    },
    AddDataFlow {
        container: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<DataFlowId>,
        from_state: StateId,
        from_key: DataPortId,
        to_state: StateId,
        to_key: DataPortId,
    },
    RemoveDataFlow {
        container: StatePath,
        id: DataFlowId,
    },
    ModifyDataFlow {
        container: StatePath,
        id: DataFlowId,
        from_state: StateId,
        from_key: DataPortId,
        to_state: StateId,
        to_key: DataPortId,
    },
    /// Changes a state's type, keeping id, name, outcomes, ports and whatever children and connections the
    /// new type can hold.
    ChangeStateType {
        path: StatePath,
        state_type: StateType,
    },
    /// Moves children (and scoped variables) of a container into a new hierarchy state, reconnecting
    /// everything that crossed the new boundary through new outcomes and ports.
    Group {
        container: StatePath,
        states: Vec<StateId>,
        #[serde(default)]
        scoped_variables: Vec<DataPortId>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        new_state_id: Option<StateId>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        name: Option<String>,
    },
    /// Dissolves a hierarchy state into its parent, connecting its children to what it was connected to.
    Ungroup {
        path: StatePath,
    },
    /// A library state's runtime value of an input or output port and its use flag.
    SetRuntimeValue {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        value: Value,
        use_runtime_value: bool,
    },
    /// Several edits applied as one (all or nothing).
    Batch {
        edits: Vec<Edit>,
    },
}

/// The result of an applied edit.
#[derive(Clone, Debug, PartialEq)]
pub struct Applied {
    /// The edit as applied, with every id it assigned filled in.
    pub edit: Edit,
    /// Undoes the edit exactly.
    pub inverse: Edit,
    /// The state whose subtree changed (`None`: only the machine header changed).
    pub scope: Option<StatePath>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    #[error(transparent)]
    Path(#[from] PathError),
    #[error("{0}")]
    Refused(String),
    #[error("{}", .0.first().map(|d| d.message.clone()).unwrap_or_default())]
    Violates(Vec<Diagnostic>),
}

fn refuse<T>(msg: impl Into<String>) -> Result<T, EditError> {
    Err(EditError::Refused(msg.into()))
}

impl Edit {
    /// A short human description, for the modification history, with state paths as ids.
    pub fn describe(&self) -> String {
        self.describe_with(&|p| p.to_string())
    }

    /// A short human description naming each state path as `state` writes it (e.g. as a path of names).
    pub fn describe_with(&self, state: &dyn Fn(&StatePath) -> String) -> String {
        let s = state;
        match self {
            Edit::AddState { parent, state, .. } => {
                format!("add {} {:?} to {}", state.state_type().class_name(), state.name, s(parent))
            }
            Edit::RemoveState { path } => format!("remove state {}", s(path)),
            Edit::ReplaceState { path, .. } => format!("restore state {}", s(path)),
            Edit::SetName { path, name } => format!("rename {} to {name:?}", s(path)),
            Edit::SetDescription { path, .. } => format!("change description of {}", s(path)),
            Edit::SetScript { path, .. } => format!("change script of {}", s(path)),
            Edit::SetSemanticData { path, .. } => format!("change semantic data of {}", s(path)),
            Edit::SetMeta { path, .. } => format!("change layout of {}", s(path)),
            Edit::SetMachineMeta { .. } => "change state machine meta data".into(),
            Edit::AddOutcome { path, name, .. } => format!("add outcome {name:?} to {}", s(path)),
            Edit::RemoveOutcome { path, id } => format!("remove outcome {id} of {}", s(path)),
            Edit::RenameOutcome { path, id, name } => format!("rename outcome {id} of {} to {name:?}", s(path)),
            Edit::AddPort { path, kind, name, .. } => format!("add {} {name:?} to {}", kind.label(), s(path)),
            Edit::RemovePort { path, kind, id } => format!("remove {} {id} of {}", kind.label(), s(path)),
            Edit::RenamePort { path, kind, id, name } => {
                format!("rename {} {id} of {} to {name:?}", kind.label(), s(path))
            }
            Edit::SetPortType { path, kind, id, data_type, .. } => {
                format!("set type of {} {id} of {} to {data_type}", kind.label(), s(path))
            }
            Edit::SetPortDefault { path, kind, id, .. } => {
                format!("set default of {} {id} of {}", kind.label(), s(path))
            }
            Edit::AddTransition { container, .. } => format!("add transition in {}", s(container)),
            Edit::RemoveTransition { container, id } => format!("remove transition {id} in {}", s(container)),
            Edit::ModifyTransition { container, id, .. } => format!("change transition {id} in {}", s(container)),
            Edit::AddDataFlow { container, .. } => format!("add data flow in {}", s(container)),
            Edit::RemoveDataFlow { container, id } => format!("remove data flow {id} in {}", s(container)),
            Edit::ModifyDataFlow { container, id, .. } => format!("change data flow {id} in {}", s(container)),
            Edit::ChangeStateType { path, state_type } => format!("change {} to {}", s(path), state_type.class_name()),
            Edit::Group { container, states, .. } => format!("group {} states in {}", states.len(), s(container)),
            Edit::Ungroup { path } => format!("ungroup {}", s(path)),
            Edit::SetRuntimeValue { path, id, .. } => format!("set runtime value of port {id} of {}", s(path)),
            Edit::Batch { edits } => match edits.len() {
                1 => edits[0].describe_with(s),
                n => format!("{n} changes"),
            },
        }
    }

    /// The state whose subtree this edit changes, and how deep the rules must be re-checked there.
    fn scope(&self, sm: &StateMachine) -> Result<(StatePath, Depth), EditError> {
        let parent_or_self = |p: &StatePath| p.parent().unwrap_or_else(|| p.clone());
        Ok(match self {
            Edit::AddState { parent, state, .. } => (parent.clone(), Depth::Child(state.id.clone())),
            Edit::RemoveState { path } => {
                let Some(parent) = path.parent() else { return refuse("the root state cannot be removed") };
                (parent, Depth::Local)
            }
            Edit::ReplaceState { path, .. } => match (path.parent(), path.last()) {
                (Some(p), Some(id)) => (p, Depth::Child(id.clone())),
                _ => (path.clone(), Depth::Subtree),
            },
            Edit::SetName { path, .. }
            | Edit::SetDescription { path, .. }
            | Edit::SetScript { path, .. }
            | Edit::SetSemanticData { path, .. }
            | Edit::SetMeta { path, .. }
            | Edit::SetRuntimeValue { path, .. } => (path.clone(), Depth::Local),
            Edit::AddOutcome { path, .. } | Edit::RemoveOutcome { path, .. } | Edit::RenameOutcome { path, .. } => {
                (parent_or_self(path), Depth::Local)
            }
            Edit::ChangeStateType { path, .. } | Edit::Ungroup { path } => (parent_or_self(path), Depth::Subtree),
            Edit::AddPort { path, kind, .. }
            | Edit::RemovePort { path, kind, .. }
            | Edit::RenamePort { path, kind, .. }
            | Edit::SetPortType { path, kind, .. }
            | Edit::SetPortDefault { path, kind, .. } => {
                if *kind == PortKind::Scoped {
                    (path.clone(), Depth::Local)
                } else {
                    (parent_or_self(path), Depth::Local)
                }
            }
            Edit::AddTransition { container, .. }
            | Edit::RemoveTransition { container, .. }
            | Edit::ModifyTransition { container, .. }
            | Edit::AddDataFlow { container, .. }
            | Edit::RemoveDataFlow { container, .. }
            | Edit::ModifyDataFlow { container, .. } => (container.clone(), Depth::Local),
            Edit::Group { container, .. } => (container.clone(), Depth::Subtree),
            Edit::SetMachineMeta { .. } | Edit::Batch { .. } => (sm.root_path(), Depth::Local),
        })
    }
}

/// How much of an edit's scope is re-checked.
#[derive(Clone, Debug, PartialEq)]
enum Depth {
    /// The scope state and its direct children.
    Local,
    /// As `Local`, plus the whole subtree of one child (one that was added or replaced).
    Child(StateId),
    /// The scope's whole subtree (states moved between levels).
    Subtree,
}

/// The rule violations within `scope` at the given depth.
fn violations(sm: &StateMachine, scope: &StatePath, depth: &Depth) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let Ok(state) = sm.state(scope) else { return out };
    if *depth == Depth::Subtree {
        rules::check_tree(state, scope, &mut out);
        return out;
    }
    rules::check_state(state, scope, &mut out);
    for child in state.children() {
        let p = scope.child(&child.id);
        if matches!(depth, Depth::Child(id) if *id == child.id) {
            rules::check_tree(child, &p, &mut out);
        } else {
            rules::check_state(child, &p, &mut out);
        }
    }
    out
}

/// Applies one edit; on any error the machine is unchanged.
pub fn apply(sm: &mut StateMachine, edit: Edit) -> Result<Applied, EditError> {
    match edit {
        Edit::Batch { edits } => apply_batch(sm, edits),
        Edit::SetMachineMeta { meta } => {
            let old = std::mem::replace(&mut sm.meta, meta.clone());
            Ok(Applied {
                edit: Edit::SetMachineMeta { meta },
                inverse: Edit::SetMachineMeta { meta: old },
                scope: None,
            })
        }
        edit => {
            let (scope, depth) = edit.scope(sm)?;
            let snapshot = sm.state(&scope)?.clone();
            let before = violations(sm, &scope, &depth);
            let result = apply_in_place(sm, edit);
            let normalized = match result {
                Ok(e) => e,
                Err(e) => {
                    restore(sm, &scope, snapshot);
                    return Err(e);
                }
            };
            let depth = match &normalized {
                Edit::AddState { state, .. } => Depth::Child(state.id.clone()),
                _ => depth,
            };
            let after = violations(sm, &scope, &depth);
            let mut new = rules::new_violations(&before, after);
            if !new.is_empty() {
                restore(sm, &scope, snapshot);
                for d in &mut new {
                    if let Some(p) = &d.state_path {
                        d.state_names = Some(sm.names_of(p));
                    }
                }
                return Err(EditError::Violates(new));
            }
            Ok(Applied {
                edit: normalized,
                inverse: Edit::ReplaceState { path: scope.clone(), state: snapshot },
                scope: Some(scope),
            })
        }
    }
}

/// Applies an edit in place **without** checking the rules and without keeping a snapshot, returning its
/// normalised form. For callers that checked the same edit (with the same ids filled in) on a view of its
/// scope holding only the elements it touches — rafcon-python's builder does, so that building a container of
/// 10,000 states stays linear. Nested batches and machine meta data go through [`apply`].
pub fn apply_unchecked(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
    match edit {
        Edit::Batch { .. } | Edit::SetMachineMeta { .. } => apply(sm, edit).map(|a| a.edit),
        edit => apply_in_place(sm, edit),
    }
}

fn restore(sm: &mut StateMachine, scope: &StatePath, snapshot: Arc<State>) {
    // The scope existed before the edit, so putting it back cannot fail.
    let _ = sm.replace_state(scope, snapshot);
}

fn apply_batch(sm: &mut StateMachine, edits: Vec<Edit>) -> Result<Applied, EditError> {
    let mut done: Vec<Applied> = Vec::with_capacity(edits.len());
    for e in edits {
        match apply(sm, e) {
            Ok(a) => done.push(a),
            Err(err) => {
                for a in done.into_iter().rev() {
                    let _ = apply(sm, a.inverse);
                }
                return Err(err);
            }
        }
    }
    let scope = common_scope(done.iter().map(|a| a.scope.as_ref()));
    let edit = Edit::Batch { edits: done.iter().map(|a| a.edit.clone()).collect() };
    let inverse = Edit::Batch { edits: done.into_iter().rev().map(|a| a.inverse).collect() };
    Ok(Applied { edit, inverse, scope })
}

fn common_scope<'a>(scopes: impl Iterator<Item = Option<&'a StatePath>>) -> Option<StatePath> {
    let mut common: Option<StatePath> = None;
    for s in scopes.flatten() {
        common = Some(match common {
            None => s.clone(),
            Some(c) => {
                let n = c.ids().iter().zip(s.ids()).take_while(|(a, b)| a == b).count();
                StatePath(c.ids()[..n.max(1)].to_vec())
            }
        });
    }
    common
}

fn container_mut<'a>(sm: &'a mut StateMachine, path: &StatePath) -> Result<&'a mut Container, EditError> {
    let s = sm.state_mut(path)?;
    let name = s.name.clone();
    s.container_mut().ok_or_else(|| EditError::Refused(format!("state {path} ({name:?}) is not a container state")))
}

/// Rejects element edits on a library state: its outcomes and ports are those of its library.
fn not_library(s: &State, path: &StatePath) -> Result<(), EditError> {
    if matches!(s.kind, StateKind::Library(_)) {
        return refuse(format!(
            "state {path} ({:?}) is a library state: its outcomes and ports are those of the library",
            s.name
        ));
    }
    Ok(())
}

/// A string default is converted to the port type (spec 1.4).
fn convert(value: Value, ty: &DataType) -> Result<Value, EditError> {
    match value {
        Value::Str(s) => convert_default(&s, ty).map_err(|e| EditError::Refused(e.to_string())),
        v => Ok(v),
    }
}

fn apply_in_place(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
    match edit {
        Edit::AddState { parent, state, index } => add_state(sm, parent, *state, index),
        Edit::RemoveState { path } => {
            let parent = path.parent().ok_or_else(|| EditError::Refused("the root state cannot be removed".into()))?;
            let id = path.last().cloned().ok_or(PathError::Empty)?;
            if id.is_decider() {
                return refuse("the decider of a barrier concurrency state cannot be removed");
            }
            let c = container_mut(sm, &parent)?;
            if c.states.shift_remove(&id).is_none() {
                return Err(PathError::NotFound { path: path.clone(), parent, missing: id }.into());
            }
            c.transitions.retain(|_, t| t.from_state.as_ref() != Some(&id) && t.to_state.as_ref() != Some(&id));
            c.data_flows.retain(|_, f| f.from_state != id && f.to_state != id);
            Ok(Edit::RemoveState { path })
        }
        Edit::ReplaceState { path, state } => {
            if path.last() != Some(&state.id) {
                return refuse(format!("the replacement for {path} has the id {}", state.id));
            }
            sm.replace_state(&path, state.clone())?;
            Ok(Edit::ReplaceState { path, state })
        }
        Edit::SetName { path, name } => {
            sm.state_mut(&path)?.name = name.clone();
            Ok(Edit::SetName { path, name })
        }
        Edit::SetDescription { path, description } => {
            let description = description.filter(|d| !d.is_empty());
            let s = sm.state_mut(&path)?;
            if matches!(s.kind, StateKind::Library(_)) {
                return refuse("a library state has the description of its library");
            }
            s.description = description.clone();
            Ok(Edit::SetDescription { path, description })
        }
        Edit::SetScript { path, script } => {
            let s = sm.state_mut(&path)?;
            match &mut s.kind {
                StateKind::Execution { script: slot } | StateKind::Decider { script: slot } => {
                    *slot = script.as_deref().map(Arc::from);
                }
                _ => {
                    return refuse(format!(
                        "state {path} ({:?}) has no script: only execution and decider states do",
                        s.name
                    ));
                }
            }
            Ok(Edit::SetScript { path, script })
        }
        Edit::SetSemanticData { path, data } => {
            if !string_keys_only(&data) || !matches!(data, Value::Dict(_)) {
                return refuse("semantic data must be a map with string keys");
            }
            sm.state_mut(&path)?.semantic_data = data.clone();
            Ok(Edit::SetSemanticData { path, data })
        }
        Edit::SetMeta { path, meta } => {
            sm.state_mut(&path)?.meta = meta.clone();
            Ok(Edit::SetMeta { path, meta })
        }
        Edit::AddOutcome { path, id, name } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let id = id.unwrap_or_else(|| s.new_outcome_id());
            if s.outcomes.contains_key(&id) {
                return refuse(format!("state {path} already has an outcome {id}"));
            }
            s.outcomes.insert(id, Outcome { id, name: name.clone() });
            Ok(Edit::AddOutcome { path, id: Some(id), name })
        }
        Edit::RemoveOutcome { path, id } => {
            if id.is_reserved() {
                return refuse(format!("outcome {id} is reserved and cannot be removed"));
            }
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            if s.outcomes.remove(&id).is_none() {
                return refuse(format!("state {path} has no outcome {id}"));
            }
            let own_id = s.id.clone();
            if let Some(c) = s.container_mut() {
                c.transitions.retain(|_, t| !(t.to_state.as_ref() == Some(&own_id) && t.to_outcome == Some(id)));
            }
            if let Some(parent) = path.parent() {
                let c = container_mut(sm, &parent)?;
                c.transitions.retain(|_, t| !(t.from_state.as_ref() == Some(&own_id) && t.from_outcome == Some(id)));
            }
            Ok(Edit::RemoveOutcome { path, id })
        }
        Edit::RenameOutcome { path, id, name } => {
            if id.is_reserved() {
                return refuse(format!("outcome {id} is reserved and cannot be renamed"));
            }
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let o = s
                .outcomes
                .get_mut(&id)
                .ok_or_else(|| EditError::Refused(format!("state {path} has no outcome {id}")))?;
            o.name = name.clone();
            Ok(Edit::RenameOutcome { path, id, name })
        }
        Edit::AddPort { path, kind, id, name, data_type, default_value } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let id = id.unwrap_or_else(|| s.new_port_id());
            if s.port(id).is_some() {
                return refuse(format!("state {path} already has a port {id}"));
            }
            let default_value = convert(default_value, &data_type)?;
            let label = s.name.clone();
            let ports = s
                .ports_mut(kind)
                .ok_or_else(|| EditError::Refused(format!("state {path} ({label:?}) cannot have scoped variables")))?;
            ports.insert(
                id,
                DataPort { id, name: name.clone(), data_type: data_type.clone(), default_value: default_value.clone() },
            );
            Ok(Edit::AddPort { path, kind, id: Some(id), name, data_type, default_value })
        }
        Edit::RemovePort { path, kind, id } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let removed = s.ports_mut(kind).and_then(|m| m.remove(&id));
            if removed.is_none() {
                return refuse(format!("state {path} has no {} {id}", kind.label()));
            }
            let own_id = s.id.clone();
            let touches =
                |f: &DataFlow| (f.from_state == own_id && f.from_key == id) || (f.to_state == own_id && f.to_key == id);
            if let Some(c) = s.container_mut() {
                c.data_flows.retain(|_, f| !touches(f));
            }
            if kind != PortKind::Scoped
                && let Some(parent) = path.parent()
            {
                container_mut(sm, &parent)?.data_flows.retain(|_, f| !touches(f));
            }
            Ok(Edit::RemovePort { path, kind, id })
        }
        Edit::RenamePort { path, kind, id, name } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let p = port_mut(s, &path, kind, id)?;
            p.name = name.clone();
            Ok(Edit::RenamePort { path, kind, id, name })
        }
        Edit::SetPortType { path, kind, id, data_type, default_value } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let p = port_mut(s, &path, kind, id)?;
            let old_type = p.data_type.clone();
            p.data_type = data_type.clone();
            let new_default = match default_value {
                Some(v) => convert(v, &data_type)?,
                None => retyped_default(&p.default_value, &old_type, &data_type),
            };
            p.default_value = new_default.clone();
            Ok(Edit::SetPortType { path, kind, id, data_type, default_value: Some(new_default) })
        }
        Edit::SetPortDefault { path, kind, id, default_value } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let p = port_mut(s, &path, kind, id)?;
            let v = convert(default_value, &p.data_type)?;
            if v.fits_type(&p.data_type) == Some(false) {
                return refuse(format!("default value {} is not of type {}", v.repr(), p.data_type));
            }
            p.default_value = v.clone();
            Ok(Edit::SetPortDefault { path, kind, id, default_value: v })
        }
        Edit::AddTransition { container, id, from_state, from_outcome, to_state, to_outcome } => {
            let own = sm.state(&container)?.id.clone();
            let c = container_mut(sm, &container)?;
            let id = id.unwrap_or_else(|| c.new_transition_id());
            if c.transitions.contains_key(&id) {
                return refuse(format!("container {container} already has a transition {id}"));
            }
            let (from_state, from_outcome) = normalize_start(&own, from_state, from_outcome);
            if from_state.is_none() && c.start_transition().is_some() {
                return refuse(format!("container {container} already has a start transition: remove it first"));
            }
            if let Some(f) = &from_state
                && let Some(o) = from_outcome
                && let Some(t) = c.transition_from(f, o)
            {
                return refuse(format!("outcome {o} of {f} already has transition {}", t.id));
            }
            c.transitions.insert(
                id,
                Transition {
                    id,
                    from_state: from_state.clone(),
                    from_outcome,
                    to_state: Some(to_state.clone()),
                    to_outcome,
                },
            );
            Ok(Edit::AddTransition { container, id: Some(id), from_state, from_outcome, to_state, to_outcome })
        }
        Edit::RemoveTransition { container, id } => {
            if container_mut(sm, &container)?.transitions.remove(&id).is_none() {
                return refuse(format!("container {container} has no transition {id}"));
            }
            Ok(Edit::RemoveTransition { container, id })
        }
        Edit::ModifyTransition { container, id, from_state, from_outcome, to_state, to_outcome } => {
            let own = sm.state(&container)?.id.clone();
            let c = container_mut(sm, &container)?;
            let (from_state, from_outcome) = normalize_start(&own, from_state, from_outcome);
            let t = c
                .transitions
                .get_mut(&id)
                .ok_or_else(|| EditError::Refused(format!("container {container} has no transition {id}")))?;
            *t = Transition {
                id,
                from_state: from_state.clone(),
                from_outcome,
                to_state: Some(to_state.clone()),
                to_outcome,
            };
            Ok(Edit::ModifyTransition { container, id, from_state, from_outcome, to_state, to_outcome })
        }
        Edit::AddDataFlow { container, id, from_state, from_key, to_state, to_key } => {
            let c = container_mut(sm, &container)?;
            let id = id.unwrap_or_else(|| c.new_data_flow_id());
            if c.data_flows.contains_key(&id) {
                return refuse(format!("container {container} already has a data flow {id}"));
            }
            c.data_flows.insert(
                id,
                DataFlow { id, from_state: from_state.clone(), from_key, to_state: to_state.clone(), to_key },
            );
            Ok(Edit::AddDataFlow { container, id: Some(id), from_state, from_key, to_state, to_key })
        }
        Edit::RemoveDataFlow { container, id } => {
            if container_mut(sm, &container)?.data_flows.remove(&id).is_none() {
                return refuse(format!("container {container} has no data flow {id}"));
            }
            Ok(Edit::RemoveDataFlow { container, id })
        }
        Edit::ModifyDataFlow { container, id, from_state, from_key, to_state, to_key } => {
            let c = container_mut(sm, &container)?;
            let f = c
                .data_flows
                .get_mut(&id)
                .ok_or_else(|| EditError::Refused(format!("container {container} has no data flow {id}")))?;
            *f = DataFlow { id, from_state: from_state.clone(), from_key, to_state: to_state.clone(), to_key };
            Ok(Edit::ModifyDataFlow { container, id, from_state, from_key, to_state, to_key })
        }
        Edit::ChangeStateType { path, state_type } => change_state_type(sm, path, state_type),
        Edit::Group { container, states, scoped_variables, new_state_id, name } => {
            group::group(sm, container, states, scoped_variables, new_state_id, name)
        }
        Edit::Ungroup { path } => group::ungroup(sm, path),
        Edit::SetRuntimeValue { path, kind, id, value, use_runtime_value } => {
            let s = sm.state_mut(&path)?;
            let port_type = s.port(id).filter(|(k, _)| *k == kind).map(|(_, p)| p.data_type.clone());
            let name = s.name.clone();
            let lib = s
                .library_mut()
                .ok_or_else(|| EditError::Refused(format!("state {path} ({name:?}) is not a library state")))?;
            let Some(ty) = port_type else {
                return refuse(format!("library state {path} has no {} {id}", kind.label()));
            };
            let value = convert(value, &ty)?;
            let (values, flags) = match kind {
                PortKind::Input => {
                    (&mut lib.input_data_port_runtime_values, &mut lib.use_runtime_value_input_data_ports)
                }
                PortKind::Output => {
                    (&mut lib.output_data_port_runtime_values, &mut lib.use_runtime_value_output_data_ports)
                }
                PortKind::Scoped => return refuse("library states have no scoped variables"),
            };
            values.insert(id, value.clone());
            flags.insert(id, use_runtime_value);
            Ok(Edit::SetRuntimeValue { path, kind, id, value, use_runtime_value })
        }
        Edit::Batch { .. } | Edit::SetMachineMeta { .. } => refuse("nested batch edits are applied by apply()"),
    }
}

fn string_keys_only(v: &Value) -> bool {
    match v {
        Value::Dict(d) => d.iter().all(|(k, v)| matches!(k, Key::Str(_)) && string_keys_only(v)),
        Value::List(items) | Value::Tuple(items) => items.iter().all(string_keys_only),
        _ => true,
    }
}

fn port_mut<'a>(
    s: &'a mut State,
    path: &StatePath,
    kind: PortKind,
    id: DataPortId,
) -> Result<&'a mut DataPort, EditError> {
    s.ports_mut(kind)
        .and_then(|m| m.get_mut(&id))
        .ok_or_else(|| EditError::Refused(format!("state {path} has no {} {id}", kind.label())))
}

/// RAFCON compat (spec 1.7): a transition from the container itself without an outcome is the start
/// transition.
pub fn normalize_start(
    own: &StateId,
    from_state: Option<StateId>,
    from_outcome: Option<OutcomeId>,
) -> (Option<StateId>, Option<OutcomeId>) {
    match (&from_state, from_outcome) {
        (Some(f), None) if f == own => (None, None),
        _ => (from_state, from_outcome),
    }
}

/// RAFCON compat (`DataPort.change_data_type`): keep a default that fits the new type, convert between int
/// and float, otherwise reset to `None`.
fn retyped_default(old: &Value, old_type: &DataType, new_type: &DataType) -> Value {
    if old.fits_type(new_type) != Some(false) {
        return old.clone();
    }
    match (old_type.name(), new_type.name(), old) {
        ("float", "int", Value::Float(f)) => Value::Int(*f as i64),
        ("int", "float", Value::Int(i)) => Value::Float(*i as f64),
        _ => Value::None,
    }
}

/// Rewrites a container's references to its own id (after the container got a new id).
fn rename_self_references(s: &mut State, old: &StateId) {
    let new = s.id.clone();
    if let Some(c) = s.container_mut() {
        for t in c.transitions.values_mut() {
            if t.to_state.as_ref() == Some(old) {
                t.to_state = Some(new.clone());
            }
        }
        for f in c.data_flows.values_mut() {
            if f.from_state == *old {
                f.from_state = new.clone();
            }
            if f.to_state == *old {
                f.to_state = new.clone();
            }
        }
    }
}

/// A state id that is neither `parent_id` nor among `taken`.
fn fresh_id(parent_id: &StateId, taken: &dyn Fn(&StateId) -> bool) -> StateId {
    loop {
        let id = StateId::random();
        if id != *parent_id && !taken(&id) {
            return id;
        }
    }
}

fn add_state(
    sm: &mut StateMachine,
    parent: StatePath,
    mut state: State,
    index: Option<usize>,
) -> Result<Edit, EditError> {
    let parent_state = sm.state(&parent)?;
    let parent_id = parent_state.id.clone();
    let parent_type = parent_state.state_type();
    let Some(c) = parent_state.container() else {
        return refuse(format!("state {parent} ({:?}) is not a container state", parent_state.name));
    };
    if let StateKind::Library(l) = &state.kind
        && l.content.is_none()
    {
        return refuse(format!(
            "library {} is not resolved; add library states through the library manager",
            l.reference()
        ));
    }
    if state.id == parent_id || c.states.contains_key(&state.id) {
        if state.id.is_decider() && parent_type == StateType::BarrierConcurrency {
            return refuse("a barrier concurrency state has exactly one decider");
        }
        let old = state.id.clone();
        state.id = fresh_id(&parent_id, &|id| c.states.contains_key(id));
        rename_self_references(&mut state, &old);
    }
    for (id, o) in reserved_outcomes() {
        state.outcomes.entry(id).or_insert(o);
    }
    let new_id = state.id.clone();
    let outcomes: Vec<OutcomeId> = state.outcomes.keys().copied().filter(|o| o.0 >= 0).collect();
    let is_decider = new_id.is_decider();
    let edit_state = state.clone();
    let c = container_mut(sm, &parent)?;
    let pos = index.unwrap_or(c.states.len()).min(c.states.len());
    c.states.shift_insert(pos, new_id.clone(), Arc::new(state));
    // RAFCON compat (spec 1.5): a child added to a barrier state is connected to the decider.
    if parent_type == StateType::BarrierConcurrency && !is_decider {
        for o in outcomes {
            if c.transition_from(&new_id, o).is_none() {
                let id = c.new_transition_id();
                c.transitions.insert(
                    id,
                    Transition {
                        id,
                        from_state: Some(new_id.clone()),
                        from_outcome: Some(o),
                        to_state: Some(StateId::decider()),
                        to_outcome: None,
                    },
                );
            }
        }
    }
    Ok(Edit::AddState { parent, state: Box::new(edit_state), index: Some(pos) })
}

fn change_state_type(sm: &mut StateMachine, path: StatePath, new_type: StateType) -> Result<Edit, EditError> {
    let s = sm.state(&path)?;
    let old_type = s.state_type();
    if matches!(old_type, StateType::Decider | StateType::Library)
        || matches!(new_type, StateType::Decider | StateType::Library)
    {
        return refuse("the type of decider and library states cannot be changed, nor can a state become one");
    }
    if old_type == new_type {
        return Ok(Edit::ChangeStateType { path, state_type: new_type });
    }
    let mut new = State::clone(s);
    let own = new.id.clone();
    let old_container = new.container().cloned();
    new.kind = match new_type {
        StateType::Execution => StateKind::Execution { script: Some(Arc::from(crate::state::DEFAULT_SCRIPT)) },
        _ => {
            let mut c = old_container.unwrap_or_default();
            if old_type == StateType::BarrierConcurrency {
                let d = StateId::decider();
                c.states.shift_remove(&d);
                c.transitions.retain(|_, t| t.from_state.as_ref() != Some(&d) && t.to_state.as_ref() != Some(&d));
                c.data_flows.retain(|_, f| f.from_state != d && f.to_state != d);
            }
            if new_type.is_concurrency() {
                c.transitions.retain(|_, t| !t.is_start() && t.to_state.as_ref() == Some(&own));
            }
            if new_type == StateType::BarrierConcurrency {
                // Only aborted/preempted may go straight to the container; everything else goes to the decider.
                c.transitions.retain(|_, t| {
                    t.from_outcome.is_some_and(|o| o.is_reserved()) && t.to_outcome.is_some_and(|o| o.is_reserved())
                });
                let decider = State::new_decider();
                let children: Vec<(StateId, Vec<OutcomeId>)> = c
                    .states
                    .values()
                    .map(|ch| (ch.id.clone(), ch.outcomes.keys().copied().filter(|o| o.0 >= 0).collect()))
                    .collect();
                c.states.insert(decider.id.clone(), Arc::new(decider));
                for (child, outcomes) in children {
                    for o in outcomes {
                        let id = c.new_transition_id();
                        c.transitions.insert(
                            id,
                            Transition {
                                id,
                                from_state: Some(child.clone()),
                                from_outcome: Some(o),
                                to_state: Some(StateId::decider()),
                                to_outcome: None,
                            },
                        );
                    }
                }
            }
            match new_type {
                StateType::Hierarchy => StateKind::Hierarchy(c),
                StateType::PreemptiveConcurrency => StateKind::PreemptiveConcurrency(c),
                _ => StateKind::BarrierConcurrency(c),
            }
        }
    };
    // Drop the connections the new type cannot hold.
    let mut found = Vec::new();
    rules::check_state(&new, &path, &mut found);
    if let Some(c) = new.container_mut() {
        for d in found {
            match d.element {
                Some(crate::diagnostic::Element::Transition(id)) => {
                    c.transitions.remove(&id);
                }
                Some(crate::diagnostic::Element::DataFlow(id)) if d.is_error() => {
                    c.data_flows.remove(&id);
                }
                _ => {}
            }
        }
    }
    sm.replace_state(&path, Arc::new(new))?;
    Ok(Edit::ChangeStateType { path, state_type: new_type })
}

/// A library state using `content` (a resolved library root): outcomes and ports are the library's, runtime
/// values start at the library's defaults with their use flags set.
pub fn library_state(name: impl Into<String>, mut lib: LibraryState, content: Arc<State>) -> State {
    let mut s = State::new(StateType::Execution, name);
    s.outcomes = content.outcomes.clone();
    s.input_data_ports = content.input_data_ports.clone();
    s.output_data_ports = content.output_data_ports.clone();
    for p in content.input_data_ports.values() {
        lib.input_data_port_runtime_values.entry(p.id).or_insert_with(|| p.default_value.clone());
        lib.use_runtime_value_input_data_ports.entry(p.id).or_insert(true);
    }
    for p in content.output_data_ports.values() {
        lib.output_data_port_runtime_values.entry(p.id).or_insert_with(|| p.default_value.clone());
        lib.use_runtime_value_output_data_ports.entry(p.id).or_insert(true);
    }
    lib.content = Some(content);
    s.kind = StateKind::Library(Box::new(lib));
    s
}
