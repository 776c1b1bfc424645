//! The functions of `rafcon_rs._native` behind the Python API (python/rafcon_rs/_api.py, docs/python.md):
//! loading a machine folder into a [`Doc`], saving and validating it (the process's library roots are
//! libraries.rs).

use crate::doc::Doc;
use crate::libraries::loader_for;
use pyo3::exceptions::{PyLookupError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafcon_model::{Diagnostic, StateMachine};
use std::path::PathBuf;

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
    diags.extend(crate::host::script_diagnostics_after(crate::init::ready, &sm, &folders));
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
