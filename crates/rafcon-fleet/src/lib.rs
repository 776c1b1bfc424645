//! Mission control for a fleet over Eclipse Zenoh (docs/fleet.md): a robot (`rafcon serve --fleet-connect`)
//! publishes every protocol event of its server under `rafcon/<robot>/<machine>/event`, answers queries
//! from a bounded cache and takes commands carrying a token ([`robot`]); a ground station (`rafcon
//! station`) runs a Zenoh router, keeps every robot's events in order and without gaps, and serves them
//! over HTTP ([`station`]).
//!
//! A crate of its own, not a module of rafcon-server: Zenoh is a large dependency that only the fleet
//! needs, and the server's protocol stays the one the fleet carries (the same `Event`s, `Command`s and
//! replies, as JSON text).
//!
//! Architecture Invariant: the link never slows the robot. The server's hub hands each event to the
//! robot's cache (a queue push under the hub's lock); a task publishes from the cache with Zenoh's
//! dropping congestion control; a station fetches what it missed from the cache.

pub mod cache;
pub mod keys;
pub mod robot;
pub mod station;
pub mod wire;
mod zconfig;

pub use robot::{RobotLink, RobotOptions};
pub use station::{Station, StationOptions};
pub use zconfig::LinkOptions;

/// What can go wrong setting up the fleet's link.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    #[error("robot name {0:?}: use letters, digits, '-', '_' and '.' (it is a part of Zenoh key expressions)")]
    BadName(String),
    #[error("Zenoh config {file}: {message}")]
    Config { file: String, message: String },
    #[error("Zenoh endpoint {endpoint:?}: {message}")]
    Endpoint { endpoint: String, message: String },
    #[error("Zenoh: {0}")]
    Zenoh(String),
    #[error("cannot listen on {0}: {1}")]
    Bind(std::net::SocketAddr, std::io::Error),
}

impl FleetError {
    pub(crate) fn zenoh(e: impl std::fmt::Display) -> FleetError {
        FleetError::Zenoh(e.to_string())
    }
}

/// Seconds since the Unix epoch.
pub(crate) fn now_s() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}
