//! Edits of a state's elements: outcomes and data ports (inputs, outputs, scoped variables) — add,
//! remove (with the connections that used them), rename, re-type, new defaults.

use super::access::retyped_default;
use super::access::{container_mut, convert, not_library, port_mut, refuse};
use super::kinds::{Edit, EditError};
use crate::machine::StateMachine;
use crate::state::{DataFlow, DataPort, Outcome, PortKind};

/// Applies an edit of an outcome or a data port, answering its normalised form.
pub(super) fn apply_element_edit(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
    match edit {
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
        Edit::SetPortType { path, kind, id, data_type, default_value, keep_default } => {
            let s = sm.state_mut(&path)?;
            not_library(s, &path)?;
            let p = port_mut(s, &path, kind, id)?;
            let old_type = p.data_type.clone();
            p.data_type = data_type.clone();
            let new_default = match default_value {
                _ if keep_default => p.default_value.clone(),
                Some(v) => convert(v, &data_type)?,
                None => retyped_default(&p.default_value, &old_type, &data_type),
            };
            p.default_value = new_default.clone();
            Ok(Edit::SetPortType { path, kind, id, data_type, default_value: Some(new_default), keep_default })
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
        edit => refuse(format!("not an edit of an outcome or port: {}", edit.describe())),
    }
}
