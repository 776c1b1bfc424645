//! The failure of a command: an [`ErrorCode`] clients act on, a message for people and, for load and
//! validation failures, the diagnostics (`{"ok": false, "error": {"code", "message", "diagnostics"}}`).

use rafcon_model::Diagnostic;
use serde::{Deserialize, Serialize};
use ts_rs::TS;

/// The `code` of a failed reply (docs/protocol.md sections 2 and 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, strum::IntoStaticStr, TS)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum ErrorCode {
    /// Not JSON, not an object, a missing or mistyped field.
    BadRequest,
    UnknownCommand,
    /// The connection's role is too low for the command.
    Forbidden,
    /// A path outside the folders the server may use, or one leading out through a link.
    ForbiddenPath,
    TooLarge,
    HelloFirst,
    ProtocolMismatch,
    NotFound,
    EditRefused,
    NothingToUndo,
    NothingToRedo,
    /// An undo another user's later edit makes impossible (it removed the state, or depends on the edit).
    UndoConflict,
    UnsavedChanges,
    IoError,
    LoadFailed,
    /// `start` on a machine with errors.
    InvalidMachine,
    AlreadyRunning,
    NotRunning,
    /// A control command the engine refuses in its present mode.
    Refused,
    NotAvailable,
    EngineError,
    GvmError,
}

impl ErrorCode {
    /// The code as it is sent.
    pub fn as_str(self) -> &'static str {
        self.into()
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The `error` of a failed reply.
#[derive(Clone, Debug, PartialEq, Serialize, TS)]
pub struct ErrorBody {
    pub code: ErrorCode,
    pub message: String,
    /// A load's or a check's problems, an edit's violations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnostics: Option<Vec<Diagnostic>>,
}

/// A command's failure, sent as `{"ok": false, "error": {...}}`.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct CommandError {
    pub code: ErrorCode,
    pub message: String,
    /// Sent as `diagnostics` (a load's or a check's problems, an edit's violations).
    pub details: Option<Vec<Diagnostic>>,
}

impl CommandError {
    pub fn new(code: ErrorCode, message: impl Into<String>) -> CommandError {
        CommandError { code, message: message.into(), details: None }
    }

    /// `bad_request`: a message that is not a command as docs/protocol.md defines it.
    pub fn bad(message: impl Into<String>) -> CommandError {
        CommandError::new(ErrorCode::BadRequest, message)
    }

    pub fn not_found(message: impl Into<String>) -> CommandError {
        CommandError::new(ErrorCode::NotFound, message)
    }

    /// The `error` of the reply.
    pub fn body(self) -> ErrorBody {
        ErrorBody { code: self.code, message: self.message, diagnostics: self.details }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value as J;

    #[test]
    fn every_code_is_sent_as_its_serde_name() {
        for code in [ErrorCode::BadRequest, ErrorCode::ForbiddenPath, ErrorCode::NothingToRedo, ErrorCode::GvmError] {
            assert_eq!(serde_json::to_value(code).unwrap(), J::String(code.as_str().into()));
        }
    }
}
