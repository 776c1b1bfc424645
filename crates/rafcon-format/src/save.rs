//! Saving a machine in the current flat layout exactly as RAFCON writes it (spec 2.2, 2.11).

use crate::core_data::encode_state;
use crate::json_text;
use crate::storage_id::storage_id;
use rafcon_model::value::JsonSink;
use rafcon_model::{Json, State, StateKind, StateMachine, Value};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Folder naming options (config `STORAGE_PATH_WITH_STATE_NAME`, `MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH`).
#[derive(Clone, Copy, Debug)]
pub struct SaveOptions {
    pub with_state_name: bool,
    pub max_name_len: Option<usize>,
}

impl Default for SaveOptions {
    fn default() -> Self {
        SaveOptions { with_state_name: true, max_name_len: None }
    }
}

impl From<&crate::Config> for SaveOptions {
    fn from(c: &crate::Config) -> Self {
        SaveOptions {
            with_state_name: c.storage_path_with_state_name,
            max_name_len: c.max_length_for_state_name_in_storage_path,
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct SaveError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T, SaveError> {
    r.map_err(|source| SaveError { path: path.to_path_buf(), source })
}

/// `fresh`: the folder was made by this save, so nothing special can be there yet.
fn write_file(path: &Path, content: &str, fresh: bool) -> Result<(), SaveError> {
    if !fresh {
        refuse_special(path)?;
    }
    io(path, std::fs::write(path, content))
}

/// Writes a JSON file as it is produced (no copy of its text in memory).
fn write_json(path: &Path, fresh: bool, emit: impl FnOnce(&mut dyn JsonSink)) -> Result<(), SaveError> {
    if !fresh {
        refuse_special(path)?;
    }
    let file = io(path, std::fs::File::create(path))?;
    let mut w = json_text::Writer::new(std::io::BufWriter::with_capacity(1 << 16, file));
    emit(&mut w);
    io(path, w.finish().map(drop))
}

/// A FIFO, socket or device where a file is to be written is refused (writing would block, or go
/// somewhere else).
fn refuse_special(path: &Path) -> Result<(), SaveError> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() && !m.is_dir() => Err(SaveError {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a regular file (a FIFO, socket or device)",
            ),
        }),
        _ => Ok(()),
    }
}

/// Saves `sm` into `dir` (created if needed) with RAFCON's default folder names.
pub fn save(sm: &StateMachine, dir: &Path) -> Result<(), SaveError> {
    save_with(sm, dir, SaveOptions::default())
}

/// Saves `sm` into `dir`. Sub-folders of a state that hold a state no longer among its children are
/// deleted; other files are left alone.
pub fn save_with(sm: &StateMachine, dir: &Path, opts: SaveOptions) -> Result<(), SaveError> {
    io(dir, std::fs::create_dir_all(dir))?;
    let header = Json::Object(vec![
        ("creation_time".into(), Json::Str(sm.creation_time.clone())),
        ("state_machine_version".into(), sm.version.as_ref().map_or(Json::Null, |v| Json::Str(v.clone()))),
        (
            "used_rafcon_version".into(),
            Json::Str(
                sm.used_rafcon_version.clone().unwrap_or_else(|| rafcon_model::RAFCON_FORMAT_VERSION.to_string()),
            ),
        ),
    ]);
    write_file(&dir.join("statemachine.json"), &json_text::write(&header), false)?;
    if matches!(&sm.meta, Value::Dict(d) if !d.is_empty()) {
        write_json(&dir.join("sm_meta_data.json"), false, |w| sm.meta.encode_into(w))?;
    }
    save_state(&sm.root, dir, opts, false)
}

/// The folder name of a child state.
pub fn folder_name(s: &State, opts: SaveOptions) -> String {
    storage_id(&s.name, s.id.as_str(), opts.with_state_name, opts.max_name_len)
}

/// Where saving `sm` into `dir` puts each state's folder (library contents not included).
pub fn folders_of(
    sm: &StateMachine,
    dir: &Path,
    opts: SaveOptions,
) -> std::collections::HashMap<rafcon_model::StatePath, PathBuf> {
    fn rec(
        s: &State,
        path: rafcon_model::StatePath,
        dir: PathBuf,
        opts: SaveOptions,
        out: &mut std::collections::HashMap<rafcon_model::StatePath, PathBuf>,
    ) {
        for c in s.children() {
            rec(c, path.child(&c.id), dir.join(folder_name(c, opts)), opts, out);
        }
        out.insert(path, dir);
    }
    let mut out = std::collections::HashMap::new();
    rec(&sm.root, sm.root_path(), dir.to_path_buf(), opts, &mut out);
    out
}

/// Writes the state's files into `dir` and its children into sub-folders; `fresh`: `dir` was made by this
/// save (empty: no file to check, no obsolete child folder to look for).
fn save_state(s: &State, dir: &Path, opts: SaveOptions, fresh: bool) -> Result<(), SaveError> {
    write_json(&dir.join("core_data.json"), fresh, |w| encode_state(s).emit(w))?;
    if let StateKind::Execution { script: Some(src) } | StateKind::Decider { script: Some(src) } = &s.kind {
        write_file(&dir.join("script.py"), src, fresh)?;
    }
    if matches!(&s.semantic_data, Value::Dict(d) if !d.is_empty()) {
        write_json(&dir.join("semantic_data.json"), fresh, |w| s.semantic_data.encode_into(w))?;
    }
    if !s.meta.is_none() {
        write_json(&dir.join("meta_data.json"), fresh, |w| s.meta.encode_into(w))?;
    }
    let Some(c) = s.container() else { return Ok(()) };
    let children: Vec<(PathBuf, &State)> =
        c.states.values().map(|ch| (dir.join(folder_name(ch, opts)), &**ch)).collect();
    if !fresh {
        remove_obsolete_children(dir, &children)?;
    }
    children.par_iter().try_for_each(|(child_dir, child)| {
        // Made now, or there already (a save over an earlier one) or its parents missing: as before.
        let made = std::fs::create_dir(child_dir).is_ok();
        if !made {
            io(child_dir, std::fs::create_dir_all(child_dir))?;
        }
        save_state(child, child_dir, opts, made)
    })
}

/// RAFCON compat (spec 2.2): state folders (with `core_data.json` or legacy `meta.json`) that belong to no
/// current child are deleted.
fn remove_obsolete_children(dir: &Path, children: &[(PathBuf, &State)]) -> Result<(), SaveError> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in rd.flatten() {
        let p = entry.path();
        let is_state_dir = entry.file_type().is_ok_and(|t| t.is_dir())
            && (p.join("core_data.json").is_file() || p.join("meta.json").is_file());
        if is_state_dir && !children.iter().any(|(c, _)| *c == p) {
            io(&p, std::fs::remove_dir_all(&p))?;
        }
    }
    Ok(())
}

/// The current time as RAFCON writes `creation_time`: `"%Y-%m-%d %H:%M:%S"`, UTC.
pub fn creation_time_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    utc_time(secs)
}

/// Seconds since the Unix epoch as `"%Y-%m-%d %H:%M:%S"`, UTC.
pub fn utc_time(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn creation_time_looks_like_rafcons() {
        let t = super::creation_time_now();
        assert_eq!(t.len(), 19, "{t}");
        assert_eq!(&t[4..5], "-");
        assert_eq!(&t[13..14], ":");
        assert!(t.as_str() > "2024-01-01 00:00:00");
    }

    #[test]
    fn utc_time_is_the_civil_date() {
        assert_eq!(super::utc_time(0), "1970-01-01 00:00:00");
        assert_eq!(super::utc_time(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(super::utc_time(1_700_000_000), "2023-11-14 22:13:20");
    }
}
