//! One module per subcommand.

pub mod bench;
pub mod save;
pub mod tree;
pub mod validate;
