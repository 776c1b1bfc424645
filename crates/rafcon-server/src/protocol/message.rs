//! The messages the server sends (docs/protocol.md section 2): replies, events, snapshots and `lagged`.

use super::error::{CommandError, ErrorBody};
use super::event::{Dialog, Event, Machine};
use super::reply::{CommandResult, LibraryRef};
use super::value::Values;
use serde::Serialize;
use serde_json::Value as J;
use ts_rs::TS;

/// A message of the server to a client, told apart by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, TS)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// The answer to the command with this `id`: `result` if `ok`, else `error`.
    Reply(Reply),
    /// An event, numbered by `seq` across all machines.
    Event {
        seq: u64,
        event: Event,
    },
    Snapshot(Snapshot),
    /// The client read too slowly and missed events after `seq`; a snapshot with `resync` follows.
    Lagged {
        seq: u64,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, TS)]
pub struct Reply {
    /// The command's `id` (null if none could be read).
    #[ts(type = "number | string | null")]
    pub id: J,
    pub ok: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<CommandResult>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorBody>,
}

impl Reply {
    pub fn new(id: J, result: Result<CommandResult, CommandError>) -> Reply {
        match result {
            Ok(r) => Reply { id, ok: true, result: Some(r), error: None },
            Err(e) => Reply { id, ok: false, result: None, error: Some(e.body()) },
        }
    }
}

/// Everything a client needs to show the server's open machines (section 4).
#[derive(Clone, Debug, PartialEq, Serialize, TS)]
pub struct Snapshot {
    /// The `seq` of the last event the snapshot contains.
    pub seq: u64,
    /// The client must replace what it knows with this snapshot.
    pub resync: bool,
    pub instance: String,
    pub machines: Vec<Machine>,
    pub global_variables: Values,
    pub libraries: Vec<LibraryRef>,
    /// The questions of running states that wait for an answer, oldest first.
    pub dialogs: Vec<Dialog>,
}
