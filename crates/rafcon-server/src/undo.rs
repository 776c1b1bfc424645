//! The modification history of one open machine, shared by its users: every edit in effect in the order it
//! was made, each with its user, and each user's undone edits. A user undoes and redoes their own edits only,
//! in their own order. Their newest edit is undone also beneath other users' later ones: the machine is
//! rebuilt from before that edit with every later edit applied again, each of which must apply as it did;
//! otherwise the undo is refused and nothing changes. Edits of the running machine's scripts are in the
//! history (and re-applied) but belong to nobody's undo.

use crate::auth::SCRIPT_USER;
use crate::protocol::Modification;
use rafcon_model::{Applied, Edit, EditError, StateMachine, StatePath, apply};
use std::collections::BTreeMap;

/// An edit in effect.
#[derive(Clone, Debug)]
struct Done {
    id: u64,
    /// `None`: made by a script of the running machine.
    user: Option<String>,
    description: String,
    applied: Applied,
    /// The machine right before the edit (it shares every state the edit did not change with the next one).
    before: StateMachine,
}

/// An edit its user undid, to be redone.
#[derive(Clone, Debug)]
struct Undone {
    id: u64,
    description: String,
    edit: Edit,
}

/// Why an undo or redo is refused (the machine is left as it was).
#[derive(Debug, thiserror::Error)]
pub enum UndoError {
    #[error("cannot undo {edit}: the state {state} was removed by {by}'s later edit ({later})")]
    StateRemoved { edit: String, state: String, by: String, later: String },
    #[error("cannot undo {edit}: the state {state} no longer exists")]
    StateGone { edit: String, state: String },
    #[error("cannot undo {edit}: {by}'s later edit ({later}) depends on it{}", reason_text(.reason))]
    LaterEditDepends { edit: String, by: String, later: String, reason: Option<Box<EditError>> },
    #[error("cannot redo {edit}: {reason}")]
    Redo { edit: String, reason: Box<EditError> },
    /// The inverse of the newest edit is refused.
    #[error(transparent)]
    Edit(#[from] EditError),
}

fn reason_text(reason: &Option<Box<EditError>>) -> String {
    reason.as_ref().map(|r| format!(": {r}")).unwrap_or_default()
}

/// An undo or redo computed on a copy of the machine, made by [`Modifications::commit`].
pub struct Plan {
    /// The machine after the change.
    pub machine: StateMachine,
    /// An edit that turns the present machine into `machine` (for the running engine to judge, for the event).
    pub edit: Edit,
    /// The state whose subtree changed (`None`: only the machine's meta data).
    pub scope: Option<StatePath>,
    /// The description of the edit undone or redone.
    pub description: String,
    /// Its entry in the modification history.
    pub id: u64,
    step: Step,
}

enum Step {
    /// Takes out entry `index`; the entries after it become `rebased`.
    Undo {
        user: String,
        index: usize,
        rebased: Vec<Done>,
    },
    Redo {
        user: String,
        done: Box<Done>,
    },
}

/// The machine's modification history.
#[derive(Debug, Default)]
pub struct Modifications {
    next_id: u64,
    done: Vec<Done>,
    undone: BTreeMap<String, Vec<Undone>>,
}

/// A state path written as the path of the states' names (`"Root/Wait"`), quoted.
fn names(sm: &StateMachine, path: &StatePath) -> String {
    format!("{:?}", sm.names_of(path))
}

/// What an edit says it does, with states named by their names in the machine it was applied to.
pub fn describe(before: &StateMachine, edit: &Edit) -> String {
    edit.describe_with(&|p| names(before, p))
}

impl Modifications {
    pub fn new() -> Modifications {
        Modifications::default()
    }

    /// Applies `user`'s edit (`None`: a script's) and records it; it clears that user's redo list only.
    /// Returns the entry's id and description.
    pub fn apply(
        &mut self,
        sm: &mut StateMachine,
        edit: Edit,
        user: Option<&str>,
    ) -> Result<(Applied, u64, String), EditError> {
        let before = sm.clone();
        let applied = apply(sm, edit)?;
        let description = describe(&before, &applied.edit);
        self.next_id += 1;
        let id = self.next_id;
        if let Some(u) = user {
            self.undone.remove(u);
        }
        let user = user.map(String::from);
        self.done.push(Done { id, user, description: description.clone(), applied: applied.clone(), before });
        Ok((applied, id, description))
    }

    /// Computes the undo of `user`'s newest edit in effect (`Ok(None)`: they have none), without making it.
    pub fn plan_undo(&self, sm: &StateMachine, user: &str) -> Result<Option<Plan>, UndoError> {
        let Some(index) = self.done.iter().rposition(|d| d.user.as_deref() == Some(user)) else { return Ok(None) };
        let undone = &self.done[index];
        let step = |rebased| Step::Undo { user: user.to_string(), index, rebased };
        if index + 1 == self.done.len() {
            // The newest edit of all: its inverse restores the machine exactly.
            let mut machine = sm.clone();
            apply(&mut machine, undone.applied.inverse.clone())?;
            return Ok(Some(Plan {
                machine,
                edit: undone.applied.inverse.clone(),
                scope: undone.applied.scope.clone(),
                description: undone.description.clone(),
                id: undone.id,
                step: step(Vec::new()),
            }));
        }
        // Beneath later edits: the states it changed must still be there...
        for path in targets(&undone.applied.edit) {
            if sm.state(&path).is_ok() {
                continue;
            }
            let state = names(&undone.before, &path);
            let edit = undone.description.clone();
            let later = self.done[index + 1..].iter().enumerate().find(|(i, _)| {
                let after = self.done.get(index + 2 + i).map_or(sm, |d| &d.before);
                self.done[index + 1 + i].before.state(&path).is_ok() && after.state(&path).is_err()
            });
            return Err(match later {
                Some((_, d)) => {
                    UndoError::StateRemoved { edit, state, by: by_name(&d.user).into(), later: d.description.clone() }
                }
                None => UndoError::StateGone { edit, state },
            });
        }
        // ...and every later edit must apply again, unchanged, to the machine without it.
        let mut machine = undone.before.clone();
        let mut rebased = Vec::with_capacity(self.done.len() - index - 1);
        let mut scopes = vec![undone.applied.scope.clone()];
        for d in &self.done[index + 1..] {
            let before = machine.clone();
            let refused = |reason| UndoError::LaterEditDepends {
                edit: undone.description.clone(),
                by: by_name(&d.user).into(),
                later: d.description.clone(),
                reason,
            };
            let applied = apply(&mut machine, d.applied.edit.clone()).map_err(|e| refused(Some(Box::new(e))))?;
            if applied.edit != d.applied.edit {
                return Err(refused(None));
            }
            scopes.push(applied.scope.clone());
            rebased.push(Done { applied, before, ..d.clone() });
        }
        let (edit, scope) = difference(sm, &machine, &scopes);
        Ok(Some(Plan {
            machine,
            edit,
            scope,
            description: undone.description.clone(),
            id: undone.id,
            step: step(rebased),
        }))
    }

    /// Computes the redo of `user`'s newest undone edit (`Ok(None)`: there is none), without making it.
    pub fn plan_redo(&self, sm: &StateMachine, user: &str) -> Result<Option<Plan>, UndoError> {
        let Some(next) = self.undone.get(user).and_then(|u| u.last()) else { return Ok(None) };
        let mut machine = sm.clone();
        let applied = apply(&mut machine, next.edit.clone())
            .map_err(|e| UndoError::Redo { edit: next.description.clone(), reason: Box::new(e) })?;
        let done = Done {
            id: next.id,
            user: Some(user.to_string()),
            description: next.description.clone(),
            applied: applied.clone(),
            before: sm.clone(),
        };
        Ok(Some(Plan {
            machine,
            edit: applied.edit,
            scope: applied.scope,
            description: next.description.clone(),
            id: next.id,
            step: Step::Redo { user: user.to_string(), done: Box::new(done) },
        }))
    }

    /// Makes a planned undo or redo: `sm` becomes the plan's machine. The plan must have been made from `sm`
    /// and this history as they are (the machine's lock held in between).
    pub fn commit(&mut self, sm: &mut StateMachine, plan: Plan) {
        *sm = plan.machine;
        match plan.step {
            Step::Undo { user, index, rebased } => {
                let undone = self.done.remove(index);
                self.done.truncate(index);
                self.done.extend(rebased);
                let entry = Undone { id: undone.id, description: undone.description, edit: undone.applied.edit };
                self.undone.entry(user).or_default().push(entry);
            }
            Step::Redo { user, done } => {
                if let Some(list) = self.undone.get_mut(&user) {
                    list.pop();
                }
                self.done.push(*done);
            }
        }
    }

    /// `user`'s edits in effect, oldest first.
    pub fn undo_list(&self, user: &str) -> Vec<String> {
        self.done.iter().filter(|d| d.user.as_deref() == Some(user)).map(|d| d.description.clone()).collect()
    }

    /// `user`'s undone edits, the next redo last.
    pub fn redo_list(&self, user: &str) -> Vec<String> {
        self.undone.get(user).map(|u| u.iter().map(|d| d.description.clone()).collect()).unwrap_or_default()
    }

    /// The undo and redo lists of every user who has either.
    pub fn lists(&self) -> BTreeMap<String, (Vec<String>, Vec<String>)> {
        let users = self.done.iter().filter_map(|d| d.user.as_deref()).chain(self.undone.keys().map(|u| u.as_str()));
        users.map(|u| (u.to_string(), (self.undo_list(u), self.redo_list(u)))).collect()
    }

    /// Every edit in effect, oldest first.
    pub fn modifications(&self) -> Vec<Modification> {
        let item =
            |d: &Done| Modification { id: d.id, by: by_name(&d.user).to_string(), description: d.description.clone() };
        self.done.iter().map(item).collect()
    }
}

/// The name an entry's user is announced by.
pub fn by_name(user: &Option<String>) -> &str {
    user.as_deref().unwrap_or(SCRIPT_USER)
}

/// The states an edit changes, which an undo beneath later edits needs to find where they were.
fn targets(edit: &Edit) -> Vec<StatePath> {
    match edit {
        Edit::AddState { parent, state, .. } => vec![parent.child(&state.id)],
        Edit::RemoveState { path } => path.parent().into_iter().collect(),
        Edit::SetMachineMeta { .. } => Vec::new(),
        Edit::Batch { edits } => edits.iter().flat_map(targets).collect(),
        Edit::ReplaceState { path, .. }
        | Edit::SetName { path, .. }
        | Edit::SetDescription { path, .. }
        | Edit::SetScript { path, .. }
        | Edit::SetSemanticData { path, .. }
        | Edit::SetMeta { path, .. }
        | Edit::AddOutcome { path, .. }
        | Edit::RemoveOutcome { path, .. }
        | Edit::RenameOutcome { path, .. }
        | Edit::AddPort { path, .. }
        | Edit::RemovePort { path, .. }
        | Edit::RenamePort { path, .. }
        | Edit::SetPortType { path, .. }
        | Edit::SetPortDefault { path, .. }
        | Edit::ChangeStateType { path, .. }
        | Edit::Ungroup { path, .. }
        | Edit::SetRuntimeValue { path, .. } => vec![path.clone()],
        Edit::AddTransition { container, .. }
        | Edit::RemoveTransition { container, .. }
        | Edit::ModifyTransition { container, .. }
        | Edit::AddDataFlow { container, .. }
        | Edit::RemoveDataFlow { container, .. }
        | Edit::ModifyDataFlow { container, .. }
        | Edit::Group { container, .. } => vec![container.clone()],
    }
}

/// The edit that turns `from` into `to` when they differ only inside the given scopes (`None`: the machine's
/// meta data): the state at the scopes' common ancestor, replaced, or the meta data alone.
fn difference(from: &StateMachine, to: &StateMachine, scopes: &[Option<StatePath>]) -> (Edit, Option<StatePath>) {
    let mut common: Option<StatePath> = None;
    for s in scopes.iter().flatten() {
        common = Some(match common {
            None => s.clone(),
            Some(c) => {
                StatePath(c.ids().iter().zip(s.ids()).take_while(|(a, b)| a == b).map(|(a, _)| a.clone()).collect())
            }
        });
    }
    let Some(mut path) = common else { return (Edit::SetMachineMeta { meta: to.meta.clone() }, None) };
    // A scope is a path in the machine of its own time: go up to a state both machines have.
    while path.len() > 1 && (from.state(&path).is_err() || to.state(&path).is_err()) {
        path = path.parent().unwrap_or_else(|| to.root_path());
    }
    if path.ids().first() != Some(&to.root.id) {
        path = to.root_path();
    }
    match to.state(&path) {
        Ok(state) => (Edit::ReplaceState { path: path.clone(), state: state.clone() }, Some(path)),
        Err(_) => (Edit::ReplaceState { path: to.root_path(), state: to.root.clone() }, Some(to.root_path())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::{State, StateType};

    fn machine() -> (StateMachine, StatePath, StatePath) {
        let mut root = State::new(StateType::Hierarchy, "Root");
        let a = State::new(StateType::Execution, "A");
        let a_id = a.id.clone();
        root.container_mut().unwrap().states.insert(a.id.clone(), Arc::new(a));
        let sm = StateMachine::new(root);
        let root_path = sm.root_path();
        let a_path = root_path.child(&a_id);
        (sm, root_path, a_path)
    }
    use std::sync::Arc;

    #[test]
    fn an_undo_beneath_another_users_edit_keeps_that_edit() {
        let (mut sm, root, a) = machine();
        let mut h = Modifications::new();
        h.apply(&mut sm, Edit::SetName { path: a.clone(), name: "A2".into() }, Some("ada")).unwrap();
        let added = State::new(StateType::Execution, "B");
        let b = root.child(&added.id);
        h.apply(&mut sm, Edit::AddState { parent: root.clone(), state: Box::new(added), index: None }, Some("bob"))
            .unwrap();
        let plan = h.plan_undo(&sm, "ada").unwrap().unwrap();
        assert_eq!(plan.description, "rename \"Root/A\" to \"A2\"");
        h.commit(&mut sm, plan);
        assert_eq!(sm.state(&a).unwrap().name, "A");
        assert_eq!(sm.state(&b).unwrap().name, "B");
        assert_eq!(h.undo_list("ada"), Vec::<String>::new());
        assert_eq!(h.redo_list("ada").len(), 1);
        assert_eq!(h.undo_list("bob").len(), 1);
    }

    #[test]
    fn an_undo_whose_state_another_user_removed_is_refused_and_changes_nothing() {
        let (mut sm, _, a) = machine();
        let mut h = Modifications::new();
        h.apply(&mut sm, Edit::SetName { path: a.clone(), name: "A2".into() }, Some("ada")).unwrap();
        h.apply(&mut sm, Edit::RemoveState { path: a.clone() }, Some("bob")).unwrap();
        let before = sm.clone();
        let err = h.plan_undo(&sm, "ada").err().expect("refused");
        assert!(
            matches!(&err, UndoError::StateRemoved { state, by, .. } if state == "\"Root/A\"" && by == "bob"),
            "{err}"
        );
        assert!(Arc::ptr_eq(&sm.root, &before.root));
        assert_eq!(h.undo_list("ada").len(), 1, "the edit stays undoable once bob's removal is undone");
    }

    #[test]
    fn a_scripts_edit_is_nobodys_to_undo() {
        let (mut sm, _, a) = machine();
        let mut h = Modifications::new();
        h.apply(&mut sm, Edit::SetName { path: a.clone(), name: "A2".into() }, None).unwrap();
        assert!(h.plan_undo(&sm, "ada").unwrap().is_none());
        assert_eq!(h.modifications()[0].by, "script");
    }
}
