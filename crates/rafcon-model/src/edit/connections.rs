//! Edits of a container's connections: transitions (the start transition included) and data flows.

use super::access::normalize_start;
use super::access::{container_mut, refuse};
use super::kinds::{Edit, EditError};
use crate::machine::StateMachine;
use crate::state::{DataFlow, Transition};

/// Applies an edit of a transition or a data flow, answering its normalised form.
pub(super) fn apply_connection_edit(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
    match edit {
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
        edit => refuse(format!("not an edit of a connection: {}", edit.describe())),
    }
}
