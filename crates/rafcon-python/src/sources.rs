//! The Python sources of `python/rafcon_rs` embedded in the binary (build.rs writes the table): the
//! `rafcon_rs` package and the `rafcon.*` module tree scripts import.

use pyo3::prelude::*;

include!(concat!(env!("OUT_DIR"), "/python_sources.rs"));

/// The text of `rel` (a path under `python/`, e.g. `rafcon_rs/_rafcon/core/singleton.py`).
pub fn source(rel: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(p, _)| *p == rel).map(|(_, s)| *s)
}

/// `rafcon_rs._native.embedded_source`: the import hook's lookup.
#[pyfunction]
pub fn embedded_source(rel: &str) -> Option<&'static str> {
    source(rel)
}
