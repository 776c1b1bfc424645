//! The fleet's Zenoh key expressions. A robot's events go under `rafcon/<robot>/<machine>/event` (events
//! without a machine, global variables', under machine `_`); its services under `rafcon/<robot>/_/…`:
//! `ping`, `snapshot`, `events` (queries), `command` (queries carrying a token), `alive` (its liveliness
//! token).

use crate::FleetError;

/// The machine part of the key of events that concern no machine; never a machine id (`m1`, `m2`, …).
pub const NO_MACHINE: &str = "_";

/// Every robot's events (a station's subscription).
pub const ALL_EVENTS: &str = "rafcon/*/*/event";
/// Every robot's liveliness token.
pub const ALL_ALIVE: &str = "rafcon/*/_/alive";

/// A robot name is one chunk of a key expression: letters, digits, `-`, `_`, `.`.
pub fn check_name(name: &str) -> Result<(), FleetError> {
    let ok = !name.is_empty()
        && name != NO_MACHINE
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok { Ok(()) } else { Err(FleetError::BadName(name.to_string())) }
}

pub fn event(robot: &str, machine: Option<&str>) -> String {
    format!("rafcon/{robot}/{}/event", machine.unwrap_or(NO_MACHINE))
}

/// A robot's service `what` (`ping`, `snapshot`, `events`, `command`, `alive`).
pub fn service(robot: &str, what: &str) -> String {
    format!("rafcon/{robot}/{NO_MACHINE}/{what}")
}

/// The robot a key of the fleet names (its second chunk).
pub fn robot_of(key: &str) -> Option<&str> {
    let mut parts = key.split('/');
    (parts.next() == Some("rafcon")).then_some(())?;
    parts.next().filter(|r| !r.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_names_are_one_key_chunk() {
        assert!(check_name("rover-1.lab_b").is_ok());
        for bad in ["", "_", "a/b", "a*", "a$b", "ro ver", "@x", "a?b", "a#b"] {
            assert!(check_name(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn keys_name_the_robot_and_the_machine() {
        assert_eq!(event("r1", Some("m2")), "rafcon/r1/m2/event");
        assert_eq!(event("r1", None), "rafcon/r1/_/event");
        assert_eq!(service("r1", "ping"), "rafcon/r1/_/ping");
        assert_eq!(robot_of("rafcon/r1/m2/event"), Some("r1"));
        assert_eq!(robot_of("other/r1"), None);
    }
}
