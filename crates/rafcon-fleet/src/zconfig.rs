//! The Zenoh configuration of a robot or a station: the user's JSON5 file (`--fleet-config`), if any, with
//! the endpoints of the command line added and the settings the fleet relies on.

use crate::FleetError;
use std::path::PathBuf;
use zenoh::Config;

/// Where the link goes.
#[derive(Clone, Debug, Default)]
pub struct LinkOptions {
    /// Zenoh endpoints to connect to (`tcp/10.0.0.5:7447`, `tls/station.lab:7447`).
    pub connect: Vec<String>,
    /// Zenoh endpoints to listen on.
    pub listen: Vec<String>,
    /// A Zenoh JSON5 configuration file (TLS certificates, access control, …).
    pub config_file: Option<PathBuf>,
}

fn set(config: &mut Config, key: &str, value: &str, file: &str) -> Result<(), FleetError> {
    config
        .insert_json5(key, value)
        .map_err(|e| FleetError::Config { file: file.to_string(), message: format!("{key}: {e}") })
}

/// Zenoh's message without the source location it appends (` at /…/endpoint.rs:615.`).
fn without_location(message: &str) -> String {
    message.split(" at /").next().unwrap_or(message).trim_end_matches('.').to_string()
}

fn endpoints(list: &[String]) -> Result<String, FleetError> {
    for e in list {
        e.parse::<zenoh::config::EndPoint>()
            .map_err(|err| FleetError::Endpoint { endpoint: e.clone(), message: without_location(&err.to_string()) })?;
    }
    Ok(serde_json::to_string(list).unwrap_or_else(|_| "[]".into()))
}

/// The configuration: `mode` is `peer` (a robot) or `router` (a station). A robot never connects to
/// anything but its endpoints (no scouting, no listening unless asked): its link is the one the user
/// gave, e.g. through a VPN or a radio.
pub fn build(opts: &LinkOptions, mode: &str) -> Result<Config, FleetError> {
    let (mut config, file) = match &opts.config_file {
        Some(f) => {
            let name = f.display().to_string();
            let c =
                Config::from_file(f).map_err(|e| FleetError::Config { file: name.clone(), message: e.to_string() })?;
            (c, name)
        }
        None => (Config::default(), "(command line)".to_string()),
    };
    set(&mut config, "mode", &format!("\"{mode}\""), &file)?;
    if opts.config_file.is_none() {
        set(&mut config, "scouting/multicast/enabled", "false", &file)?;
        set(&mut config, "scouting/gossip/enabled", "false", &file)?;
        if mode == "peer" {
            set(&mut config, "listen/endpoints", "[]", &file)?;
        }
        // Queries and handshakes cross links with seconds of delay.
        set(&mut config, "transport/unicast/open_timeout", "30000", &file)?;
        set(&mut config, "transport/unicast/accept_timeout", "30000", &file)?;
    }
    if !opts.connect.is_empty() {
        set(&mut config, "connect/endpoints", &endpoints(&opts.connect)?, &file)?;
    }
    if !opts.listen.is_empty() {
        set(&mut config, "listen/endpoints", &endpoints(&opts.listen)?, &file)?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_endpoint_is_named_without_zenohs_source_location() {
        let opts = LinkOptions { connect: vec!["nonsense".into()], ..Default::default() };
        let e = build(&opts, "peer").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("\"nonsense\""), "{e}");
        assert!(!e.contains(".rs:"), "{e}");
    }

    #[test]
    fn a_missing_config_file_is_named() {
        let opts = LinkOptions { config_file: Some("no/such/fleet.json5".into()), ..Default::default() };
        let e = build(&opts, "router").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("no/such/fleet.json5"), "{e}");
    }

    #[test]
    fn endpoints_of_the_command_line_are_set() {
        let opts = LinkOptions { listen: vec!["tcp/127.0.0.1:7999".into()], ..Default::default() };
        let config = build(&opts, "router").unwrap_or_default();
        assert!(config.to_string().contains("tcp/127.0.0.1:7999"), "{config}");
    }
}
