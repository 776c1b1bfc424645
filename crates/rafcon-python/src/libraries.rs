//! The process's library roots (RAFCON's library manager): the loader state machines and library states made
//! by programs resolve against, and the functions of `rafcon_rs._native` that set and read them.

use pyo3::exceptions::{PyLookupError, PyOSError};
use pyo3::prelude::*;
use rafcon_format::{Config, LibraryPaths, Loader};
use rafcon_model::{Diagnostic, State};
use std::path::{Path, PathBuf};
use std::sync::{Arc, PoisonError, RwLock};

/// The library roots of the process (RAFCON's `library_manager`), with its loader and its cache: none until
/// they are set (`library_manager.initialize()`, `rafcon_rs.set_library_paths`), as in RAFCON.
fn process_loader() -> &'static RwLock<Arc<Loader>> {
    static LOADER: std::sync::OnceLock<RwLock<Arc<Loader>>> = std::sync::OnceLock::new();
    LOADER.get_or_init(|| RwLock::new(Arc::new(Loader::new(LibraryPaths::new()))))
}

/// The loader RAFCON's start-up would have: the user's config (`~/.config/rafcon/config.yaml` if present) and
/// `RAFCON_LIBRARY_PATH`, else the built-in default roots.
fn default_loader() -> (Loader, Vec<Diagnostic>) {
    let config = Config::default_location().and_then(|f| Config::load(&f).ok()).map(|(c, _)| c).unwrap_or_default();
    let env = std::env::var("RAFCON_LIBRARY_PATH").ok();
    let (libs, diags) = LibraryPaths::from_sources(Some(&config), env.as_deref(), &[]);
    (Loader::new(libs), diags)
}

pub fn current_loader() -> Arc<Loader> {
    process_loader().read().unwrap_or_else(PoisonError::into_inner).clone()
}

/// The content and version of library `library_path/library_name` from the process's library roots.
pub fn process_library(
    library_path: &str,
    library_name: &str,
) -> Result<(Arc<State>, Option<String>), rafcon_format::LibraryLookupError> {
    current_loader().library_content(library_path, library_name)
}

/// A loader for `libraries` (root key → folder, as LIBRARY_PATHS) and a config file; both `None`: the
/// process's library roots (`process`) or those `rafcon run` would use (the user's config, RAFCON_LIBRARY_PATH).
pub(crate) fn loader_for(
    libraries: Option<Vec<(String, String)>>,
    config: Option<&str>,
    process: bool,
) -> PyResult<(Arc<Loader>, Vec<Diagnostic>, Option<Config>)> {
    if libraries.is_none() && config.is_none() {
        if process {
            return Ok((current_loader(), Vec::new(), None));
        }
        let (loader, diags) = default_loader();
        return Ok((Arc::new(loader), diags, None));
    }
    let environment = true;
    let mut diags = Vec::new();
    let config = match config {
        Some(f) => {
            let (c, d) = Config::load(Path::new(f)).map_err(|e| PyOSError::new_err(e.to_string()))?;
            diags.extend(d);
            Some(c)
        }
        None => None,
    };
    let explicit: Vec<(String, PathBuf)> =
        libraries.unwrap_or_default().into_iter().map(|(k, v)| (k, PathBuf::from(v))).collect();
    let env = if environment { std::env::var("RAFCON_LIBRARY_PATH").ok() } else { None };
    // With explicit roots and no config, no built-in default either (what was asked for is what is mounted).
    let (libs, d) = LibraryPaths::from_sources(config.as_ref(), env.as_deref(), &explicit);
    diags.extend(d);
    Ok((Arc::new(Loader::new(libs)), diags, config))
}

/// Sets the process's library roots (RAFCON's `library_manager.initialize()` after `LIBRARY_PATHS` was set):
/// `roots` in order; `environment`: `RAFCON_LIBRARY_PATH` too. Returns the warnings (missing folders).
#[pyfunction]
#[pyo3(signature = (roots, environment = true))]
pub fn set_library_roots(roots: Vec<(String, String)>, environment: bool) -> Vec<(String, String)> {
    let expanded: Vec<rafcon_format::LibraryRoot> =
        roots.iter().map(|(k, v)| rafcon_format::LibraryRoot::new(k, v, None)).collect();
    let mut config = Config { library_paths: Some(expanded), ..Config::default() };
    config.file = None;
    let env = if environment { std::env::var("RAFCON_LIBRARY_PATH").ok() } else { None };
    let (libs, diags) = LibraryPaths::from_sources(Some(&config), env.as_deref(), &[]);
    *process_loader().write().unwrap_or_else(PoisonError::into_inner) = Arc::new(Loader::new(libs));
    diags.into_iter().map(|d| (d.code, d.message)).collect()
}

/// The process's library roots: (root key, folder).
#[pyfunction]
pub fn library_roots() -> Vec<(String, String)> {
    current_loader().libraries().roots().iter().map(|(k, d)| (k.clone(), d.display().to_string())).collect()
}

/// Every library of the process's roots: (library_path, library_name, folder).
#[pyfunction]
pub fn libraries() -> Vec<(String, String, String)> {
    current_loader()
        .libraries()
        .libraries()
        .into_iter()
        .map(|e| (e.library_path, e.library_name, e.folder.display().to_string()))
        .collect()
}

/// The folder of library `library_path/library_name` in the process's roots; `LookupError` saying why not.
#[pyfunction]
pub fn library_folder(library_path: &str, library_name: &str) -> PyResult<String> {
    current_loader()
        .libraries()
        .resolve(library_path, library_name)
        .map(|p| p.display().to_string())
        .map_err(|e| PyLookupError::new_err(e.to_string()))
}

/// Forgets the libraries read so far (a library changed on disk).
#[pyfunction]
pub fn refresh_libraries() {
    current_loader().clear_cache();
}
