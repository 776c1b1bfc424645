//! The Python script host: runs RAFCON's `script.py` files unchanged in an embedded CPython through PyO3.
//! `execute(self, inputs, outputs, gvm)` gets RAFCON's `self` (spec 4.4) and `gvm` (spec 4.5); Python
//! objects travel between states untouched as opaque handles; `print` and `self.logger` reach the
//! engine's log, tagged with the state.
//!
//! Architecture Invariant: the only crate that links Python. The GIL is held only while Python code runs:
//! every wait a script can call (`preemptive_wait`, locked global variables) releases it.

mod convert;
mod host;
mod init;
mod interrupt;
mod proxy;

pub use convert::{PyHandle, from_py, plain_value, to_py};
pub use host::PythonHost;
pub use init::{InitError, build_python, init_python};
pub use proxy::shared_gvm;
