//! Undo and redo over applied edits, one history per machine.

use super::apply::apply;
use super::kinds::{Applied, Edit, EditError};
use crate::machine::StateMachine;

/// The modification history of one machine: every applied edit with its inverse.
#[derive(Default, Debug, Clone)]
pub struct EditHistory {
    done: Vec<Applied>,
    undone: Vec<Applied>,
}

impl EditHistory {
    pub fn new() -> EditHistory {
        EditHistory::default()
    }

    /// Applies an edit and records it; a new edit clears the redo list.
    pub fn apply(&mut self, sm: &mut StateMachine, edit: Edit) -> Result<&Applied, EditError> {
        self.record(apply(sm, edit)?);
        Ok(self.done.last().expect("just pushed"))
    }

    /// Records an edit applied elsewhere (by a faster path than [`apply`]); a new edit clears the redo list.
    pub fn record(&mut self, applied: Applied) {
        self.undone.clear();
        self.done.push(applied);
    }

    /// Forgets every recorded edit.
    pub fn clear(&mut self) {
        self.done.clear();
        self.undone.clear();
    }

    /// Undoes the newest edit. `Ok(None)` when there is nothing to undo.
    pub fn undo(&mut self, sm: &mut StateMachine) -> Result<Option<&Applied>, EditError> {
        let Some(last) = self.done.pop() else { return Ok(None) };
        match apply(sm, last.inverse.clone()) {
            Ok(_) => {
                self.undone.push(last);
                Ok(self.undone.last())
            }
            Err(e) => {
                self.done.push(last);
                Err(e)
            }
        }
    }

    /// Re-applies the newest undone edit. `Ok(None)` when there is nothing to redo.
    pub fn redo(&mut self, sm: &mut StateMachine) -> Result<Option<&Applied>, EditError> {
        let Some(next) = self.undone.pop() else { return Ok(None) };
        match apply(sm, next.edit.clone()) {
            Ok(applied) => {
                self.done.push(applied);
                Ok(self.done.last())
            }
            Err(e) => {
                self.undone.push(next);
                Err(e)
            }
        }
    }

    /// The applied edits, oldest first.
    pub fn done(&self) -> &[Applied] {
        &self.done
    }

    /// The undone edits, newest undone last.
    pub fn undone(&self) -> &[Applied] {
        &self.undone
    }

    pub fn can_undo(&self) -> bool {
        !self.done.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.undone.is_empty()
    }
}
