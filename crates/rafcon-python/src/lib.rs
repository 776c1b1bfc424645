//! The Python script host: runs RAFCON's `script.py` files unchanged in an embedded CPython through PyO3.
//! `execute(self, inputs, outputs, gvm)` gets RAFCON's `self` (spec 4.4: an instance of RAFCON's state
//! classes, whose Python side is python/rafcon_rs, embedded) and `gvm` (spec 4.5); Python objects travel
//! between states untouched as opaque handles; `print` and `self.logger` reach the engine's log, tagged
//! with the state. Scripts import from the user's virtual environment (env.rs).
//!
//! Architecture Invariant: the only crate that links Python. The GIL is held only while Python code runs:
//! every wait a script can call (`preemptive_wait`, locked global variables) releases it.

mod api;
mod convert;
mod doc;
mod env;
mod errors;
mod host;
mod init;
mod interrupt;
mod libraries;
mod module;
mod proxy;
mod run;
mod scoped;
mod sources;
mod state;
mod view;

pub use convert::{PyHandle, from_py, plain_value, to_py};
pub use env::{PythonEnvironment, PythonReport, Venv, VenvSource, VenvUse, build_python, build_version, environment};
pub use host::{CompileError, PythonHost};
pub use init::{InitError, is_extension, set_command_mode};
pub use module::{compile_error, extension_module, init_python, report, script_diagnostics};
pub use proxy::shared_gvm;
