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

pub use command::{Command, CommandName};
pub use error::{CommandError, ErrorCode};
pub use event::{
    BreakpointView, ChangeKind, Dialog, Event, ExecutionView, HeldView, HistoryBranch, HistoryItem, HistoryItemKind,
    Machine, ModelText, OutcomeRef, Values,
};

use rafcon_model::Value;
use serde_json::Value as J;

/// A value as the protocol carries it: RAFCON's JSON conventions (docs/protocol.md section 3: tuples and
/// types as `__jsonqualname__`/`__type__` objects, Python objects without a JSON form as their `repr`,
/// `NaN`/`Infinity` as strings). Every value the server or the debugger sends is written by this function
/// (or by `Value`'s `Serialize`, which is the same).
pub fn value_json(v: &Value) -> J {
    serde_json::to_value(v).unwrap_or(J::Null)
}

/// Named values (port values, global variables) as the protocol carries them, by name.
pub fn values(named: impl IntoIterator<Item = (String, Value)>) -> Values {
    named.into_iter().collect()
}

/// The protocol's name of a run (`r1`, `r2`, … per engine).
pub fn run_id(run: rafcon_engine::RunId) -> String {
    format!("r{}", run.0)
}
