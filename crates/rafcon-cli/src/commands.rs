//! One module per subcommand.

pub mod bench;
pub mod debug;
pub mod doctor;
pub mod history;
pub mod run;
pub mod save;
pub mod serve;
#[cfg(feature = "fleet")]
pub mod serve_fleet;
#[cfg(feature = "fleet")]
pub mod station;
pub mod tree;
pub mod validate;
