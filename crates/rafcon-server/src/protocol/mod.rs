//! The wire protocol of docs/protocol.md as Rust types, its one home: the commands clients send
//! ([`Command`], each with the role it needs), the events the server publishes ([`Event`]), the error codes
//! of failed replies ([`ErrorCode`]) and how values are written ([`value_json`]). The server dispatches on
//! these types; `rafcon debug --json` prints the same [`Event`]s.
//!
//! The types derive `ts_rs::TS` beside serde's traits: the GUI's TypeScript types (gui/src/net/protocol/)
//! are generated from them by the test `tests/protocol_ts.rs`, which fails when the checked-in files are
//! stale (`RAFCON_WRITE_TS=1 cargo test -p rafcon-server --test protocol_ts` writes them anew).

pub mod command;
pub mod error;
pub mod event;
pub mod message;
pub mod reply;
pub mod value;

pub use command::{Command, CommandName};
pub use error::{CommandError, ErrorBody, ErrorCode};
pub use event::{
    BreakpointView, ChangeKind, Dialog, Event, ExecutionView, HeldView, HistoryBranch, HistoryItem, HistoryItemKind,
    Machine, ModelText, Modification, OutcomeRef,
};
pub use message::{Reply, ServerMessage, Snapshot};
pub use reply::*;
pub use value::{Values, run_id, value_json, values};

/// Who sends a command: the role of its connection and its user (the token's name, else the name its `hello`
/// gave; `by` of `edit` events, the owner of an undo history).
pub struct Caller {
    pub role: crate::auth::Role,
    pub name: String,
}

/// A command's `result`, or its error reply.
pub type CmdResult = Result<CommandResult, CommandError>;
