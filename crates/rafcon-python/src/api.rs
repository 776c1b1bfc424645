//! The functions of `rafcon_rs._native` behind the Python API (python/rafcon_rs/_api.py, docs/python.md):
//! loading a machine folder into a [`Doc`], saving and validating it, and the process's library roots
//! (RAFCON's library manager: the roots state machines and library states made by programs resolve against).

use crate::doc::Doc;
use pyo3::exceptions::{PyLookupError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafcon_format::{Config, LibraryPaths, Loader};
use rafcon_model::{Diagnostic, State, StateMachine};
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
fn loader_for(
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

/// A diagnostic as a dict: `severity`, `rule`, `message`, `file`, `state_path`, `state_names`.
pub fn diagnostic_dict<'py>(py: Python<'py>, d: &Diagnostic) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("severity", if d.is_error() { "error" } else { "warning" })?;
    out.set_item("rule", &d.code)?;
    out.set_item("message", &d.message)?;
    out.set_item("file", d.file.as_ref().map(|f| f.display().to_string()))?;
    out.set_item("state_path", d.state_path.as_ref().map(|p| p.to_string()))?;
    out.set_item("state_names", &d.state_names)?;
    Ok(out)
}

/// What `load` returns: the doc (`None` if nothing could be loaded) and the diagnostics as dicts.
type Loaded<'py> = (Option<Py<Doc>>, Vec<Bound<'py, PyDict>>);

/// Loads the machine folder `path`: (the doc, or `None` if there is no readable root; the diagnostics of
/// loading and checking it as dicts). `libraries`: root key → folder; `config`: a RAFCON config.yaml; neither:
/// the process's library roots (`process_roots`, RAFCON's library manager) or those of `rafcon run`.
#[pyfunction]
#[pyo3(signature = (path, libraries = None, config = None, process_roots = false))]
pub fn load<'py>(
    py: Python<'py>,
    path: PathBuf,
    libraries: Option<Vec<(String, String)>>,
    config: Option<String>,
    process_roots: bool,
) -> PyResult<Loaded<'py>> {
    let (loader, mut diags, config) = loader_for(libraries, config.as_deref(), process_roots)?;
    let l = loader.clone();
    let p = path.clone();
    let loaded = py.detach(move || l.load(&p));
    let file_diags: Vec<Diagnostic> = diags.iter().cloned().chain(loaded.file_diagnostics().iter().cloned()).collect();
    diags.extend(loaded.diagnostics.iter().cloned());
    let out = diags.iter().map(|d| diagnostic_dict(py, d)).collect::<PyResult<Vec<_>>>()?;
    let Some(sm) = loaded.machine else { return Ok((None, out)) };
    let doc = Doc::new(py, sm)?;
    {
        let mut d = doc.get().lock();
        d.folders = loaded.folders;
        d.file_system_path = Some(std::fs::canonicalize(&loaded.dir).unwrap_or(loaded.dir));
        d.loader = Some(loader);
        d.file_diagnostics = file_diags;
        d.config = config;
        d.dirty = false;
    }
    Ok((Some(doc), out))
}

/// Sets the machine header of a doc (`statemachine.json`): the user's version, the creation time and the
/// RAFCON version to write.
#[pyfunction]
pub fn set_header(doc: Py<Doc>, version: Option<String>, creation_time: String, used_rafcon_version: Option<String>) {
    let mut d = doc.get().lock();
    d.sm.version = version;
    d.sm.creation_time = creation_time;
    d.sm.used_rafcon_version = used_rafcon_version;
}

/// RAFCON's folder name of a state (`storage.get_storage_id_for_state`).
#[pyfunction]
#[pyo3(signature = (name, state_id, with_name = true, max_name_len = None))]
pub fn storage_id(name: &str, state_id: &str, with_name: bool, max_name_len: Option<usize>) -> String {
    rafcon_format::storage_id(name, state_id, with_name, max_name_len)
}

/// A YAML text read as PyYAML's `safe_load` reads it (RAFCON's config files), as Python values.
#[pyfunction]
pub fn load_yaml<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    let v = rafcon_format::yaml::load(text).map_err(|e| crate::errors::value_error(e.to_string()))?;
    yaml_to_py(py, &v)
}

fn yaml_to_py<'py>(py: Python<'py>, v: &rafcon_format::yaml::YamlValue) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    use rafcon_format::yaml::YamlValue as Y;
    Ok(match v {
        Y::Null => py.None().into_bound(py),
        Y::Bool(b) => b.into_bound_py_any(py)?,
        Y::Int(i) => i.into_bound_py_any(py)?,
        Y::Float(f) => f.into_bound_py_any(py)?,
        Y::Str(s) | Y::Timestamp(s) | Y::Binary(s) => s.into_bound_py_any(py)?,
        Y::Seq(items) => {
            let l = pyo3::types::PyList::empty(py);
            for i in items {
                l.append(yaml_to_py(py, i)?)?;
            }
            l.into_any()
        }
        Y::Map(entries) => {
            let d = PyDict::new(py);
            for (k, v) in entries {
                d.set_item(yaml_to_py(py, k)?, yaml_to_py(py, v)?)?;
            }
            d.into_any()
        }
    })
}

/// Writes the doc to `path` as RAFCON writes it (byte-identical to `rafcon save`), its states' folders named
/// by the config's `STORAGE_PATH_WITH_STATE_NAME` and `MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH`; the doc's
/// folders are then those of `path`.
#[pyfunction]
#[pyo3(signature = (doc, path, with_state_name = true, max_name_len = None))]
pub fn save(
    py: Python<'_>,
    doc: Py<Doc>,
    path: PathBuf,
    with_state_name: bool,
    max_name_len: Option<usize>,
) -> PyResult<()> {
    let opts = rafcon_format::SaveOptions { with_state_name, max_name_len };
    let sm: StateMachine = doc.get().lock().sm.clone();
    let p = path.clone();
    py.detach(move || rafcon_format::save_with(&sm, &p, opts)).map_err(|e| PyOSError::new_err(e.to_string()))?;
    let mut d = doc.get().lock();
    let folder = std::fs::canonicalize(&path).unwrap_or(path);
    d.folders = rafcon_format::folders_of(&d.sm, &folder, opts);
    d.file_system_path = Some(folder);
    d.dirty = false;
    Ok(())
}

/// What `rafcon validate` says of the doc as it is now: the problems found when it was loaded (files,
/// libraries), the model's rules and checks, and every script compiled.
#[pyfunction]
pub fn validate<'py>(py: Python<'py>, doc: Py<Doc>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let (sm, folders, mut diags) = {
        let d = doc.get().lock();
        (d.sm.clone(), d.folders.clone(), d.file_diagnostics.clone())
    };
    let checked = py.detach(|| rafcon_format::checked(&sm, &folders));
    diags.extend(checked);
    diags.extend(crate::host::script_diagnostics(&sm, &folders));
    diags.iter().map(|d| diagnostic_dict(py, d)).collect()
}

/// The doc's machine as the server protocol carries it (`rafcon tree --json`), as JSON text.
#[pyfunction]
pub fn machine_json(doc: Py<Doc>) -> PyResult<String> {
    let sm = doc.get().lock().sm.clone();
    serde_json::to_string(&sm).map_err(|e| crate::errors::value_error(e.to_string()))
}

/// Undoes (`redo` false) or redoes the doc's newest edit; whether there was one.
#[pyfunction]
pub fn undo(py: Python<'_>, doc: Py<Doc>, redo: bool) -> PyResult<bool> {
    let mut d = doc.get().lock();
    let r = if redo { d.redo() } else { d.undo() };
    r.map(|e| e.is_some()).map_err(|e| crate::errors::edit_error(py, e))
}

/// Keeps (or stops keeping) the doc's edits for undo.
#[pyfunction]
pub fn keep_history(doc: Py<Doc>, keep: bool) {
    let mut d = doc.get().lock();
    d.keep_history = keep;
    if !keep {
        d.clear_history();
    }
}

/// (can undo, can redo, changed since loaded or saved, the machine folder).
#[pyfunction]
pub fn doc_status(doc: Py<Doc>) -> (bool, bool, bool, Option<String>) {
    let d = doc.get().lock();
    (d.can_undo(), d.can_redo(), d.dirty, d.file_system_path.as_ref().map(|p| p.display().to_string()))
}

/// The machine's header: (version, creation_time, used_rafcon_version, number of states).
#[pyfunction]
pub fn doc_header(doc: Py<Doc>) -> (Option<String>, String, Option<String>, usize) {
    let d = doc.get().lock();
    (d.sm.version.clone(), d.sm.creation_time.clone(), d.sm.used_rafcon_version.clone(), d.sm.root.count_states())
}

/// Makes `machine` (a `StateMachine` object) the parent of the doc's root, or none.
#[pyfunction]
#[pyo3(signature = (doc, machine = None))]
pub fn set_machine(doc: Py<Doc>, machine: Option<Py<PyAny>>) {
    doc.get().lock().machine = machine;
}

/// The path of state ids of the state `text` names in the doc (ids, names or a mix, as every command takes
/// them); `LookupError` with the closest paths otherwise.
#[pyfunction]
pub fn resolve_path(doc: Py<Doc>, text: &str) -> PyResult<String> {
    let sm = doc.get().lock().sm.clone();
    rafcon_model::StateLookup::new(&sm)
        .resolve(text)
        .map(|p| p.to_string())
        .map_err(|e| PyLookupError::new_err(e.to_string()))
}
