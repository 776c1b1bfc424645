//! The small helpers every kind of edit uses: finding the container or port an edit names, refusing
//! edits of a library state's own elements, converting values to a port's type, fresh state ids.

use super::kinds::EditError;
use crate::ids::{DataPortId, OutcomeId, StateId, StatePath};
use crate::machine::StateMachine;
use crate::state::{Container, DataPort, PortKind, State, StateKind};
use crate::value::{DataType, Key, Value, convert_default};

pub(super) fn refuse<T>(msg: impl Into<String>) -> Result<T, EditError> {
    Err(EditError::Refused(msg.into()))
}

pub(super) fn container_mut<'a>(sm: &'a mut StateMachine, path: &StatePath) -> Result<&'a mut Container, EditError> {
    let s = sm.state_mut(path)?;
    if s.container().is_none() {
        return refuse(format!("state {path} ({:?}) is not a container state", s.name));
    }
    s.container_mut().ok_or_else(|| EditError::Refused(format!("state {path} is not a container state")))
}

/// Rejects element edits on a library state: its outcomes and ports are those of its library.
pub(super) fn not_library(s: &State, path: &StatePath) -> Result<(), EditError> {
    if matches!(s.kind, StateKind::Library(_)) {
        return refuse(format!(
            "state {path} ({:?}) is a library state: its outcomes and ports are those of the library",
            s.name
        ));
    }
    Ok(())
}

/// A string default is converted to the port type (spec 1.4).
pub(super) fn convert(value: Value, ty: &DataType) -> Result<Value, EditError> {
    match value {
        Value::Str(s) => convert_default(&s, ty).map_err(|e| EditError::Refused(e.to_string())),
        v => Ok(v),
    }
}

pub(super) fn port_mut<'a>(
    s: &'a mut State,
    path: &StatePath,
    kind: PortKind,
    id: DataPortId,
) -> Result<&'a mut DataPort, EditError> {
    s.ports_mut(kind)
        .and_then(|m| m.get_mut(&id))
        .ok_or_else(|| EditError::Refused(format!("state {path} has no {} {id}", kind.label())))
}

pub(super) fn string_keys_only(v: &Value) -> bool {
    match v {
        Value::Dict(d) => d.iter().all(|(k, v)| matches!(k, Key::Str(_)) && string_keys_only(v)),
        Value::List(items) | Value::Tuple(items) => items.iter().all(string_keys_only),
        _ => true,
    }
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
pub(super) fn retyped_default(old: &Value, old_type: &DataType, new_type: &DataType) -> Value {
    // RAFCON compat (`change_data_type`): between float and int a `None` default becomes 0 (its check is
    // whether the type of the default inherits from the new type, and NoneType does not).
    match (old_type.name(), new_type.name(), old) {
        ("float", "int", Value::None) => return Value::Int(0),
        ("int", "float", Value::None) => return Value::Float(0.0),
        _ => {}
    }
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
pub(super) fn rename_self_references(s: &mut State, old: &StateId) {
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
pub(super) fn fresh_id(parent_id: &StateId, taken: &dyn Fn(&StateId) -> bool) -> StateId {
    loop {
        let id = StateId::random();
        if id != *parent_id && !taken(&id) {
            return id;
        }
    }
}
