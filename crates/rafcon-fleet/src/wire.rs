//! The fleet's messages besides the protocol's own (which it carries unchanged: an event is its
//! `{"type":"event","seq":N,"event":…}` text, a command's answer its `{"type":"reply",…}`).

use serde::{Deserialize, Serialize};
use serde_json::Value as J;

/// A robot's answer to `ping`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ping {
    /// The newest event's sequence number.
    pub seq: u64,
    /// The oldest event the robot's cache still holds.
    pub oldest: u64,
    /// Names this run of the robot's server (sequence numbers of another run mean nothing).
    pub instance: String,
}

/// The first line of the answer to `events?after=N`; the events follow, one message text a line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventsHeader {
    pub oldest: u64,
    pub newest: u64,
    pub instance: String,
}

/// A station's command to a robot: `command` is the protocol's command object (docs/protocol.md section
/// 6), `token` one of the robot's tokens; `id` counts the station's commands from 1, so that the robot
/// applies each once and in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandRequest {
    pub station: String,
    pub id: u64,
    #[serde(default)]
    pub token: Option<String>,
    pub command: J,
}

/// An event message as the fleet reads it: its `seq` and its `event`.
#[derive(Clone, Debug, Deserialize)]
pub struct EventMessage {
    pub seq: u64,
    pub event: rafcon_server::protocol::Event,
}
