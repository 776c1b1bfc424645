//! [`NoExecution`]: the execution backend of a server that only edits, which the tests of files, links and
//! hostile input run against (no engine, no Python). The real one is `engine_exec::EngineExecution`; the
//! trait is `server::Execution`.

use crate::protocol::{Caller, CmdResult};
use crate::protocol::{Command, CommandError, ErrorCode};
use crate::server::{Execution, Server};
use rafcon_model::Edit;
use std::sync::Arc;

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
