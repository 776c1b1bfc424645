//! Applying an edit: at its scope, re-checked against the rules of spec section 3, all or nothing, answered
//! with its normalised form and its inverse; batches; the unchecked path for callers that checked already.

use super::access::refuse;
use super::kinds::{Applied, Edit, EditError};
use super::{connections, elements, group, states};
use crate::diagnostic::Diagnostic;
use crate::ids::{StateId, StatePath};
use crate::machine::StateMachine;
use crate::rules;
use crate::state::{PortKind, State};
use std::sync::Arc;

impl Edit {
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
            Edit::ChangeStateType { path, .. } | Edit::Ungroup { path, .. } => (parent_or_self(path), Depth::Subtree),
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
            // RAFCON compat (spec 4.3): the data_type setter leaves a default that no longer fits; the
            // mismatch stays a warning of `rafcon validate` (and undoing an edit may bring it back).
            let keeps_default =
                matches!(edit, Edit::SetPortType { keep_default: true, .. } | Edit::ReplaceState { .. });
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
            if keeps_default {
                new.retain(|d| d.code != "default-type-mismatch");
            }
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

/// Applies one edit in place, without the rules: by the kind of edit.
fn apply_in_place(sm: &mut StateMachine, edit: Edit) -> Result<Edit, EditError> {
    match edit {
        Edit::Group { container, states, scoped_variables, new_state_id, name, counters, .. } => {
            group::group(sm, container, states, scoped_variables, new_state_id, name, counters)
        }
        Edit::Ungroup { path, counters, .. } => group::ungroup(sm, path, counters),
        Edit::Batch { .. } | Edit::SetMachineMeta { .. } => refuse("nested batch edits are applied by apply()"),
        e @ (Edit::AddState { .. }
        | Edit::RemoveState { .. }
        | Edit::ReplaceState { .. }
        | Edit::SetName { .. }
        | Edit::SetDescription { .. }
        | Edit::SetScript { .. }
        | Edit::SetSemanticData { .. }
        | Edit::SetMeta { .. }
        | Edit::SetRuntimeValue { .. }
        | Edit::ChangeStateType { .. }) => states::apply_state_edit(sm, e),
        e @ (Edit::AddOutcome { .. }
        | Edit::RemoveOutcome { .. }
        | Edit::RenameOutcome { .. }
        | Edit::AddPort { .. }
        | Edit::RemovePort { .. }
        | Edit::RenamePort { .. }
        | Edit::SetPortType { .. }
        | Edit::SetPortDefault { .. }) => elements::apply_element_edit(sm, e),
        e @ (Edit::AddTransition { .. }
        | Edit::RemoveTransition { .. }
        | Edit::ModifyTransition { .. }
        | Edit::AddDataFlow { .. }
        | Edit::RemoveDataFlow { .. }
        | Edit::ModifyDataFlow { .. }) => connections::apply_connection_edit(sm, e),
    }
}
