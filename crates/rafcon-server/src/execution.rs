//! The execution side of the protocol (execution control, breakpoints, global variables, history),
//! behind a trait so that the protocol layer does not depend on how machines are run. It has one real
//! implementation (`engine_exec::EngineExecution`); [`NoExecution`] is the editing-only server the tests of
//! files, links and hostile input run against (no engine, no Python).

use crate::Server;
use crate::commands::{Caller, CmdResult};
use crate::protocol::{Command, CommandError, ErrorCode};
use rafcon_model::{Edit, StatePath};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

pub trait Execution: Send + Sync {
    /// Execution, breakpoint, global-variable and history commands.
    fn command(&self, server: &Arc<Server>, caller: &Caller, cmd: Command) -> CmdResult;
    /// Whether an edit (or undo/redo, `None`) may be applied to machine `machine_id` now (`edit_refused`
    /// if not).
    fn check_live_edit(&self, machine_id: &str, edit: Option<&Edit>) -> Result<(), CommandError>;
    /// The model of `machine_id` changed (containers waiting for a transition re-check it).
    fn model_changed(&self, machine_id: &str);
    /// Stops the machine if it runs and forgets its engine (before closing it).
    fn stop(&self, machine_id: &str) -> Result<(), CommandError>;
    /// The machine was saved: its states' folders (breakpoint keys, script files) are these now.
    fn folders_changed(&self, _machine_id: &str, _folders: &HashMap<StatePath, PathBuf>) {}
}

/// A server that only edits: every execution command is refused.
pub struct NoExecution;

impl Execution for NoExecution {
    fn command(&self, _: &Arc<Server>, _: &Caller, cmd: Command) -> CmdResult {
        let name = cmd.name().as_str();
        Err(CommandError::new(ErrorCode::NotAvailable, format!("{name}: this server cannot execute machines")))
    }

    fn check_live_edit(&self, _: &str, _: Option<&Edit>) -> Result<(), CommandError> {
        Ok(())
    }

    fn model_changed(&self, _: &str) {}

    fn stop(&self, _: &str) -> Result<(), CommandError> {
        Ok(())
    }
}
