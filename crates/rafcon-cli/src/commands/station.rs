//! `rafcon station`: a ground station for a fleet of robots over Zenoh (docs/fleet.md) — a Zenoh router
//! that keeps every robot's events and serves them, the fleet page and the robots' commands over HTTP.

use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Zenoh endpoint to listen on for robots and other stations (repeatable; default tcp/[::]:7447).
    #[arg(long, value_name = "ENDPOINT")]
    pub fleet_listen: Vec<String>,
    /// Zenoh endpoint to connect to: another station, or a robot that listens (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub fleet_connect: Vec<String>,
    /// A Zenoh JSON5 configuration file (TLS certificates, access control, endpoints).
    #[arg(long, value_name = "FILE")]
    pub fleet_config: Option<PathBuf>,
    /// Address of the HTTP side (fleet page, /api/fleet): HOST:PORT, port 0 picks a free port.
    #[arg(long, default_value = "127.0.0.1:8767", value_parser = super::serve::parse_bind)]
    pub bind: SocketAddr,
    /// Token with the editor role (repeatable), printed in the URL; it is passed on with the commands
    /// sent to robots, which check it against their own tokens.
    #[arg(long, value_name = "TOKEN")]
    pub token: Vec<String>,
    /// File with `ROLE TOKEN` lines (repeatable).
    #[arg(long, value_name = "F")]
    pub token_file: Vec<PathBuf>,
    /// How many events the station keeps per robot.
    #[arg(long, value_name = "N", default_value_t = rafcon_fleet::station::store::DEFAULT_EVENTS)]
    pub events_per_robot: usize,
}

pub fn run(args: Args) -> u8 {
    let (tokens, shown) = match super::serve::tokens(&args.token, &args.token_file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("rafcon station: {e}");
            return 2;
        }
    };
    let opts = rafcon_fleet::StationOptions {
        link: rafcon_fleet::LinkOptions {
            connect: args.fleet_connect,
            listen: args.fleet_listen,
            config_file: args.fleet_config,
        },
        bind: args.bind,
        tokens,
        events_per_robot: args.events_per_robot.max(1),
    };
    let rt = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("rafcon station: {e}");
            return 1;
        }
    };
    rt.block_on(async move {
        let station = match rafcon_fleet::station::start(opts).await {
            Ok(s) => s,
            Err(e) => {
                eprintln!("rafcon station: {e}");
                return if matches!(e, rafcon_fleet::FleetError::Bind(..)) { 1 } else { 2 };
            }
        };
        crate::output::println(&format!("rafcon station: listening on http://{}/?token={shown}", station.addr));
        let _ = tokio::signal::ctrl_c().await;
        eprintln!("rafcon station: shutting down");
        station.close().await;
        0
    })
}
