//! Reading a state folder's files while loading: one directory listing per folder, files that are no
//! regular files (FIFOs, devices) refused with a diagnostic, JSON read as Python's `json` reads it.

use crate::json_text;
use rafcon_model::{Diagnostic, Json, Value};
use std::path::{Path, PathBuf};

/// The entries of a folder, read with one directory listing.
pub(super) struct Listing {
    /// Regular files (also through symlinks).
    pub(super) files: Vec<std::ffi::OsString>,
    /// Entries that are neither files nor folders: FIFOs, sockets, devices (also through symlinks).
    pub(super) special: Vec<std::ffi::OsString>,
    /// Sub-folders with their file type: `true` if reached through a symlink.
    pub(super) dirs: Vec<(PathBuf, std::ffi::OsString, bool)>,
}

impl Listing {
    pub(super) fn read(dir: &Path) -> std::io::Result<Listing> {
        let mut l = Listing { files: Vec::new(), special: Vec::new(), dirs: Vec::new() };
        for entry in std::fs::read_dir(dir)?.flatten() {
            let Ok(ft) = entry.file_type() else { continue };
            if ft.is_dir() {
                l.dirs.push((entry.path(), entry.file_name(), false));
            } else if ft.is_symlink() {
                let p = entry.path();
                match std::fs::metadata(&p) {
                    Ok(m) if m.is_dir() => l.dirs.push((p, entry.file_name(), true)),
                    Ok(m) if m.is_file() => l.files.push(entry.file_name()),
                    Ok(_) => l.special.push(entry.file_name()),
                    // A dangling symlink is no file.
                    Err(_) => {}
                }
            } else if ft.is_file() {
                l.files.push(entry.file_name());
            } else {
                l.special.push(entry.file_name());
            }
        }
        l.dirs.sort();
        Ok(l)
    }

    pub(super) fn has(&self, name: &str) -> bool {
        self.files.iter().any(|f| f == name)
    }

    /// Reports `name` if it is there but no regular file; `true` if so.
    pub(super) fn special(&self, dir: &Path, name: &str, diags: &mut Vec<Diagnostic>) -> bool {
        let found = self.special.iter().any(|f| f == name);
        if found {
            diags.push(not_a_file(&dir.join(name)));
        }
        found
    }
}

pub(super) fn not_a_file(file: &Path) -> Diagnostic {
    Diagnostic::error(
        "not-a-file",
        format!("{} is not a regular file (a FIFO, socket or device); it is not read", file.display()),
    )
    .in_file(file)
}

/// The contents of a regular file; `None` if it is none. The file is opened without blocking: a FIFO
/// opened by mistake would wait for a writer.
fn read_bytes(file: &Path) -> std::io::Result<Option<Vec<u8>>> {
    use std::io::Read;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let mut f = options.open(file)?;
    let meta = f.metadata()?;
    if !meta.is_file() {
        return Ok(None);
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize + 1);
    f.read_to_end(&mut bytes)?;
    Ok(Some(bytes))
}

pub(super) fn read_text(file: &Path, diags: &mut Vec<Diagnostic>) -> Option<String> {
    match read_bytes(file) {
        Ok(None) => {
            diags.push(not_a_file(file));
            None
        }
        Ok(Some(bytes)) => match String::from_utf8(bytes) {
            Ok(s) => Some(s),
            Err(e) => {
                diags.push(
                    Diagnostic::error(
                        "file-not-utf8",
                        format!("{} is not valid UTF-8 (byte {})", file.display(), e.utf8_error().valid_up_to()),
                    )
                    .in_file(file),
                );
                None
            }
        },
        Err(e) => {
            diags.push(
                Diagnostic::error("file-unreadable", format!("cannot read {}: {e}", file.display())).in_file(file),
            );
            None
        }
    }
}

pub(super) fn read_json(file: &Path, diags: &mut Vec<Diagnostic>) -> Option<Json> {
    let text = read_text(file, diags)?;
    match json_text::parse(&text) {
        Ok(j) => Some(j),
        Err(e) => {
            diags.push(
                Diagnostic::error("json-syntax", format!("{} is not valid JSON: {e}", file.display())).in_file(file),
            );
            None
        }
    }
}

/// Reads an optional JSON file that exists, decoded by `decode`; problems are only warnings (RAFCON ignores
/// them).
pub(super) fn read_optional_json(file: &Path, diags: &mut Vec<Diagnostic>, decode: fn(Json) -> Value) -> Option<Value> {
    let mut local = Vec::new();
    let j = read_json(file, &mut local);
    for mut d in local {
        d.severity = rafcon_model::Severity::Warning;
        d.message.push_str("; the file is ignored");
        diags.push(d);
    }
    j.map(decode)
}

pub(super) fn header_string(j: &Json, key: &str) -> Option<Option<String>> {
    match j.get(key)? {
        Json::Null => Some(None),
        Json::Str(s) => Some(Some(s.clone())),
        other => Some(Some(Value::from_json(other.clone()).repr())),
    }
}
