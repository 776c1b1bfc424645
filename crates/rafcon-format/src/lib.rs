//! RAFCON's on-disk format: a folder with `statemachine.json` and one folder per state (spec section 2).
//! Loads the flat layout and the older nested ones, saves the flat layout byte for byte as RAFCON does, and
//! resolves library states against the library roots.
//!
//! Architecture Invariant: the only crate that reads or writes state machine files; it knows nothing of
//! execution.

mod classes;
mod config;
mod core_data;
pub mod json_text;
mod library;
mod load;
mod save;
mod storage_id;
pub mod yaml;

pub use config::{Config, ConfigError, DEFAULT_LIBRARY_PATHS, LibraryRoot, rafcon_lib_path, shipped_libraries};
pub use library::{LibraryEntry, LibraryLookupError, LibraryPaths};
pub use load::{Layout, Loaded, Loader, checked, load};
pub use save::{SaveError, SaveOptions, creation_time_now, folder_name, folders_of, save, save_with, utc_time};
pub use storage_id::{sanitize, storage_id};
