//! The wire protocol of docs/protocol.md as Rust types, its one home: the commands clients send
//! ([`Command`], each with the role it needs), the events the server publishes ([`Event`]), the error codes
//! of failed replies ([`ErrorCode`]) and how values are written ([`value_json`]). The server dispatches on
//! these types; `rafcon debug --json` prints the same [`Event`]s.
//!
//! The types derive `Serialize` and `Deserialize` only, with plain field types (strings, numbers, options,
//! vectors, maps and the model's own serde types), so that `schemars::JsonSchema` or `ts_rs::TS` can be
//! derived beside them to generate the GUI's types.

pub mod command;
pub mod error;
pub mod event;
pub mod value;

pub use command::{Command, CommandName};
pub use error::{CommandError, ErrorCode};
pub use event::{
    BreakpointView, ChangeKind, Dialog, Event, ExecutionView, HeldView, HistoryBranch, HistoryItem, HistoryItemKind,
    Machine, ModelText, OutcomeRef,
};
pub use value::{Values, run_id, value_json, values};

use serde_json::Value as J;

/// Who sends a command: the role of its connection and the name its `hello` gave (`by` of `edit` events).
pub struct Caller {
    pub role: crate::auth::Role,
    pub name: String,
}

/// A command's `result`, or its error reply.
pub type CmdResult = Result<J, CommandError>;
