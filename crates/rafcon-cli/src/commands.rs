//! One module per subcommand.

pub mod save;
pub mod tree;
pub mod validate;
