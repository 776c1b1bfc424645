//! Edits of whole states and their own fields: add, remove, replace, rename, script, description, semantic
//! and meta data, a library state's runtime values, a change of state type.

use super::access::{container_mut, convert, fresh_id, refuse, rename_self_references, string_keys_only};
use super::kinds::{Edit, EditError};
use crate::ids::{OutcomeId, StateId, StatePath};
use crate::machine::{PathError, StateMachine};
use crate::rules;
use crate::state::{LibraryState, PortKind, State, StateKind, StateType, Transition, reserved_outcomes};
use crate::value::Value;
use std::sync::Arc;

/// Applies an edit of a state itself (see the module), answering its normalised form.
pub(super) fn apply_state_edit(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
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
        Edit::ChangeStateType { path, state_type } => change_state_type(sm, path, state_type),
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
        edit => refuse(format!("not an edit of a state: {}", edit.describe())),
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
