//! `rafcon serve`'s options for joining a fleet over Zenoh (`--robot`, `--fleet-connect`, …; docs/fleet.md),
//! with the cargo feature `fleet`.

use std::path::PathBuf;

/// Joining a fleet (docs/fleet.md).
#[derive(clap::Args)]
pub struct FleetArgs {
    /// Join a fleet over Zenoh: connect to this endpoint (`tcp/10.0.0.5:7447`, `tls/station:7447`;
    /// repeatable). Needs --robot.
    #[arg(long, value_name = "ENDPOINT", requires = "robot")]
    pub fleet_connect: Vec<String>,
    /// A Zenoh JSON5 configuration file (TLS certificates, access control, endpoints). Needs --robot.
    #[arg(long, value_name = "FILE", requires = "robot")]
    pub fleet_config: Option<PathBuf>,
    /// This robot's name in the fleet (letters, digits, '-', '_', '.').
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// How much event text the robot keeps for stations that missed events, in MiB.
    #[arg(long, value_name = "MIB", default_value_t = rafcon_fleet::cache::DEFAULT_BYTES / (1024 * 1024))]
    pub fleet_cache_mib: usize,
}

/// A robot's link, prepared before the server starts (its feed sees the server's first event).
pub struct Prepared {
    opts: rafcon_fleet::RobotOptions,
    feed: std::sync::Arc<rafcon_fleet::robot::Feed>,
}

impl Prepared {
    pub fn tap(&self) -> rafcon_server::hub::Tap {
        self.feed.tap()
    }

    /// Joins the fleet with the running server.
    pub async fn join(
        self,
        server: std::sync::Arc<rafcon_server::Server>,
    ) -> Result<rafcon_fleet::RobotLink, rafcon_fleet::FleetError> {
        let robot = self.opts.robot.clone();
        let link = rafcon_fleet::robot::start(server, self.feed, self.opts).await?;
        eprintln!("rafcon serve: in the fleet as robot {robot}");
        Ok(link)
    }
}

impl FleetArgs {
    /// The link of `--robot`, checked (None without `--robot`).
    pub fn prepare(&self) -> Result<Option<Prepared>, rafcon_fleet::FleetError> {
        let Some(opts) = self.options() else { return Ok(None) };
        rafcon_fleet::robot::check(&opts)?;
        let feed = rafcon_fleet::robot::Feed::new(opts.cache_bytes);
        Ok(Some(Prepared { opts, feed }))
    }

    fn options(&self) -> Option<rafcon_fleet::RobotOptions> {
        let robot = self.robot.clone()?;
        let link = rafcon_fleet::LinkOptions {
            connect: self.fleet_connect.clone(),
            listen: Vec::new(),
            config_file: self.fleet_config.clone(),
        };
        Some(rafcon_fleet::RobotOptions { robot, link, cache_bytes: self.fleet_cache_mib.max(1) * 1024 * 1024 })
    }
}
