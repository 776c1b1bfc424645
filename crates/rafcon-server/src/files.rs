//! Every file the server reads or writes for a client, kept inside the allowed folders (the opened
//! machines' folders, the library roots, `--workspace` folders) — symbolic links included.
//!
//! * [`confine`] turns a client's path into a canonical path under an allowed folder.
//! * [`check_links`] refuses a folder that leads out through a symbolic link, before it is loaded (the
//!   whole tree) and after (every folder the loader read, libraries included), so that a link that appeared
//!   meanwhile is caught too.
//! * Writing never follows a link: [`Dir`] opens each folder from its allowed folder down with
//!   `O_NOFOLLOW`, relative to the folder above (`openat`), creates missing ones with `mkdirat`, and opens
//!   files with `O_NOFOLLOW | O_NONBLOCK` (a FIFO in their place is refused, not waited on). A link made
//!   between a check and a write therefore cannot redirect the write. [`save_machine`] lets
//!   `rafcon_format` write the machine into a private staging folder and installs it from there this way.

use crate::protocol::{CommandError, ErrorCode};
use rafcon_format::SaveOptions;
use rafcon_model::StateMachine;
use rustix::fs::{AtFlags, FileType, Mode, OFlags};
use std::collections::HashSet;
use std::ffi::{OsStr, OsString};
use std::io::Write;
use std::os::fd::OwnedFd;
use std::path::{Component, Path, PathBuf};

fn forbidden(why: String) -> CommandError {
    CommandError::new(ErrorCode::ForbiddenPath, why)
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> CommandError {
    CommandError::new(ErrorCode::IoError, format!("{}: {e}", path.display()))
}

/// Whether a canonical path lies in one of the allowed folders.
pub fn inside(roots: &[PathBuf], p: &Path) -> bool {
    roots.iter().any(|r| p.starts_with(r))
}

fn outside_message(roots: &[PathBuf], p: &Path) -> String {
    format!(
        "{} is outside the folders this server may use ({})",
        p.display(),
        roots.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(", ")
    )
}

/// Resolves `path` inside the allowed folders; `must_exist` for reading. A path that does not exist yet
/// must not climb with `..` and its nearest existing ancestor must be inside.
pub fn confine(roots: &[PathBuf], path: &Path, must_exist: bool) -> Result<PathBuf, CommandError> {
    if roots.is_empty() {
        return Err(forbidden("this server was started without folders; no files can be opened or written".into()));
    }
    if path.as_os_str().as_encoded_bytes().contains(&0) {
        return Err(CommandError::new(ErrorCode::BadRequest, "a path must not contain NUL characters"));
    }
    let abs = if path.is_absolute() { path.to_path_buf() } else { roots[0].join(path) };
    // `symlink_metadata`: a dangling link exists (and is resolved, which fails) rather than being created.
    let resolved = if abs.symlink_metadata().is_ok() {
        std::fs::canonicalize(&abs).map_err(|e| io_error(&abs, e))?
    } else {
        if must_exist {
            return Err(CommandError::new(ErrorCode::NotFound, format!("{} does not exist", abs.display())));
        }
        if abs.components().any(|c| matches!(c, Component::ParentDir)) {
            return Err(forbidden(format!("{} may not contain '..'", abs.display())));
        }
        let mut existing = abs.clone();
        let mut rest = Vec::new();
        while existing.symlink_metadata().is_err() {
            let Some(name) = existing.file_name() else { break };
            rest.push(name.to_os_string());
            existing.pop();
        }
        let mut p = std::fs::canonicalize(&existing).map_err(|e| io_error(&existing, e))?;
        for n in rest.into_iter().rev() {
            p.push(n);
        }
        p
    };
    if inside(roots, &resolved) { Ok(resolved) } else { Err(forbidden(outside_message(roots, &resolved))) }
}

/// How deep [`check_links`] follows folders (the loader refuses deeper machines anyway).
const MAX_DEPTH: usize = 128;

/// Refuses `dir` if one of its entries is a symbolic link to something outside the allowed folders — with
/// `recursive`, in the whole tree below it, following links that stay inside. A dangling link is left
/// alone (nothing can be read through it now; the check after loading sees it if it changed).
pub fn check_links(roots: &[PathBuf], dir: &Path, recursive: bool) -> Result<(), CommandError> {
    let mut seen = HashSet::new();
    check_links_in(roots, dir, recursive, 0, &mut seen)
}

fn check_links_in(
    roots: &[PathBuf],
    dir: &Path,
    recursive: bool,
    depth: usize,
    seen: &mut HashSet<PathBuf>,
) -> Result<(), CommandError> {
    let real = std::fs::canonicalize(dir).map_err(|e| io_error(dir, e))?;
    if !inside(roots, &real) {
        return Err(forbidden(link_message(roots, dir, &real)));
    }
    if depth > MAX_DEPTH || !seen.insert(real) {
        return Ok(());
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in entries.flatten() {
        let Ok(ft) = entry.file_type() else { continue };
        let p = entry.path();
        if ft.is_symlink() {
            let Ok(target) = std::fs::canonicalize(&p) else { continue };
            if !inside(roots, &target) {
                return Err(forbidden(link_message(roots, &p, &target)));
            }
            if recursive && target.is_dir() {
                check_links_in(roots, &p, true, depth + 1, seen)?;
            }
        } else if recursive && ft.is_dir() {
            check_links_in(roots, &p, true, depth + 1, seen)?;
        }
    }
    Ok(())
}

fn link_message(roots: &[PathBuf], link: &Path, target: &Path) -> String {
    format!(
        "{} leads to {} through a symbolic link; {} (add its folder with --workspace to allow it)",
        link.display(),
        target.display(),
        outside_message(roots, target)
    )
}

/// Checks what a load read: the machine folder and every state folder (library contents included) must be
/// inside the allowed folders, and so must what their links lead to.
pub fn check_loaded(roots: &[PathBuf], loaded: &rafcon_format::Loaded) -> Result<(), CommandError> {
    check_links(roots, &loaded.dir, false)?;
    for folder in loaded.folders.values() {
        check_links(roots, folder, false)?;
    }
    Ok(())
}

/// A folder opened from its allowed folder down without following a symbolic link anywhere below it.
pub struct Dir {
    fd: OwnedFd,
    path: PathBuf,
}

fn dir_flags() -> OFlags {
    OFlags::RDONLY | OFlags::DIRECTORY | OFlags::NOFOLLOW | OFlags::CLOEXEC
}

impl Dir {
    /// Opens the canonical `path` (inside an allowed folder, see [`confine`]): the allowed folder by its
    /// path, checked afterwards through the descriptor, then each folder below relative to the one above
    /// with `O_NOFOLLOW`; `create` makes the missing ones.
    pub fn open(roots: &[PathBuf], path: &Path, create: bool) -> Result<Dir, CommandError> {
        let root = roots
            .iter()
            .filter(|r| path.starts_with(r))
            .max_by_key(|r| r.as_os_str().len())
            .ok_or_else(|| forbidden(outside_message(roots, path)))?;
        let fd = rustix::fs::open(root, OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC, Mode::empty())
            .map_err(|e| io_error(root, e))?;
        #[cfg(target_os = "linux")]
        {
            let real = std::fs::read_link(format!("/proc/self/fd/{}", std::os::fd::AsRawFd::as_raw_fd(&fd)));
            if real.as_deref().is_ok_and(|r| r != root) {
                return Err(forbidden(format!("{} was moved or replaced while in use", root.display())));
            }
        }
        let mut dir = Dir { fd, path: root.clone() };
        for c in path.strip_prefix(root).unwrap_or(Path::new("")).components() {
            let Component::Normal(name) = c else {
                return Err(forbidden(format!("{} is not a plain path below {}", path.display(), root.display())));
            };
            dir = dir.child(name, create)?.ok_or_else(|| {
                CommandError::new(ErrorCode::NotFound, format!("{} does not exist", dir.path.join(name).display()))
            })?;
        }
        Ok(dir)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The sub-folder `name`; `None` if missing (and not to be created). A link in its place is refused.
    pub fn child(&self, name: &OsStr, create: bool) -> Result<Option<Dir>, CommandError> {
        let path = self.path.join(name);
        let open = || rustix::fs::openat(&self.fd, name, dir_flags(), Mode::empty());
        let fd = match open() {
            Ok(fd) => fd,
            Err(rustix::io::Errno::NOENT) if create => {
                match rustix::fs::mkdirat(&self.fd, name, Mode::from_raw_mode(0o777)) {
                    Ok(()) | Err(rustix::io::Errno::EXIST) => {}
                    Err(e) => return Err(io_error(&path, e)),
                }
                open().map_err(|e| self.refusal(&path, e))?
            }
            Err(rustix::io::Errno::NOENT) => return Ok(None),
            Err(e) => return Err(self.refusal(&path, e)),
        };
        Ok(Some(Dir { fd, path }))
    }

    /// Why `path` could not be opened as a folder: a link (or other file) in its place is refused.
    fn refusal(&self, path: &Path, e: rustix::io::Errno) -> CommandError {
        match e {
            rustix::io::Errno::LOOP | rustix::io::Errno::NOTDIR => {
                let what = if self.is_link(path.file_name().unwrap_or_default()) {
                    "a symbolic link; the server does not write through links"
                } else {
                    "not a folder"
                };
                forbidden(format!("{} is {what}", path.display()))
            }
            e => io_error(path, e),
        }
    }

    fn is_link(&self, name: &OsStr) -> bool {
        rustix::fs::statat(&self.fd, name, AtFlags::SYMLINK_NOFOLLOW)
            .is_ok_and(|st| FileType::from_raw_mode(st.st_mode) == FileType::Symlink)
    }

    /// Whether `name` is a regular file here (a link does not count).
    pub fn has_file(&self, name: &str) -> bool {
        rustix::fs::statat(&self.fd, name, AtFlags::SYMLINK_NOFOLLOW)
            .is_ok_and(|st| FileType::from_raw_mode(st.st_mode) == FileType::RegularFile)
    }

    /// Writes the file `name` here (created or truncated); a link, FIFO or device in its place is refused.
    pub fn write_file(&self, name: &OsStr, content: &[u8]) -> Result<(), CommandError> {
        let path = self.path.join(name);
        let flags =
            OFlags::WRONLY | OFlags::CREATE | OFlags::NOFOLLOW | OFlags::NONBLOCK | OFlags::CLOEXEC | OFlags::NOCTTY;
        let fd = rustix::fs::openat(&self.fd, name, flags, Mode::from_raw_mode(0o666)).map_err(|e| match e {
            rustix::io::Errno::LOOP => {
                forbidden(format!("{} is a symbolic link; the server does not write through links", path.display()))
            }
            rustix::io::Errno::NXIO => forbidden(format!("{} is a FIFO, not a file", path.display())),
            e => io_error(&path, e),
        })?;
        let st = rustix::fs::fstat(&fd).map_err(|e| io_error(&path, e))?;
        if FileType::from_raw_mode(st.st_mode) != FileType::RegularFile {
            return Err(forbidden(format!("{} is not a regular file", path.display())));
        }
        rustix::fs::ftruncate(&fd, 0).map_err(|e| io_error(&path, e))?;
        std::fs::File::from(fd).write_all(content).map_err(|e| io_error(&path, e))
    }

    /// The entries here with their types, links not followed.
    pub fn entries(&self) -> Result<Vec<(OsString, FileType)>, CommandError> {
        let dir = rustix::fs::Dir::read_from(&self.fd).map_err(|e| io_error(&self.path, e))?;
        let mut out = Vec::new();
        for entry in dir {
            let entry = entry.map_err(|e| io_error(&self.path, e))?;
            let name: &OsStr = std::os::unix::ffi::OsStrExt::from_bytes(entry.file_name().to_bytes());
            if name == "." || name == ".." {
                continue;
            }
            let ty = match entry.file_type() {
                FileType::Unknown => rustix::fs::statat(&self.fd, name, AtFlags::SYMLINK_NOFOLLOW)
                    .map_or(FileType::Unknown, |st| FileType::from_raw_mode(st.st_mode)),
                t => t,
            };
            out.push((name.to_os_string(), ty));
        }
        out.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(out)
    }

    /// Deletes the entry `name` and, for a folder, everything in it; links are removed, never followed.
    pub fn remove(&self, name: &OsStr) -> Result<(), CommandError> {
        let path = self.path.join(name);
        if let Some(sub) = self.child(name, false).ok().flatten() {
            for (n, _) in sub.entries()? {
                sub.remove(&n)?;
            }
            rustix::fs::unlinkat(&self.fd, name, AtFlags::REMOVEDIR).map_err(|e| io_error(&path, e))
        } else {
            match rustix::fs::unlinkat(&self.fd, name, AtFlags::empty()) {
                Ok(()) | Err(rustix::io::Errno::NOENT) => Ok(()),
                Err(e) => Err(io_error(&path, e)),
            }
        }
    }
}

/// Saves `sm` into the folder `target` (canonical, inside an allowed folder) as `rafcon_format::save_with`
/// does — same files, same deletion of state folders that belong to no state any more — without following
/// a symbolic link anywhere below the allowed folder.
pub fn save_machine(
    roots: &[PathBuf],
    sm: &StateMachine,
    target: &Path,
    opts: SaveOptions,
) -> Result<(), CommandError> {
    let staging = tempfile::Builder::new()
        .prefix("rafcon-save-")
        .tempdir()
        .map_err(|e| CommandError::new(ErrorCode::IoError, format!("cannot make a staging folder: {e}")))?;
    rafcon_format::save_with(sm, staging.path(), opts)
        .map_err(|e| CommandError::new(ErrorCode::IoError, e.to_string()))?;
    let dir = Dir::open(roots, target, true)?;
    install(staging.path(), &dir)
}

/// Copies the staged machine folder `from` into `to`, state folder by state folder.
fn install(from: &Path, to: &Dir) -> Result<(), CommandError> {
    let mut children = HashSet::new();
    let mut entries: Vec<_> = std::fs::read_dir(from).map_err(|e| io_error(from, e))?.flatten().collect();
    entries.sort_by_key(|e| e.file_name());
    for entry in entries {
        let name = entry.file_name();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            let sub = to.child(&name, true)?.ok_or_else(|| io_error(&to.path.join(&name), "cannot be made"))?;
            install(&entry.path(), &sub)?;
            children.insert(name);
        } else {
            let content = std::fs::read(entry.path()).map_err(|e| io_error(&entry.path(), e))?;
            to.write_file(&name, &content)?;
        }
    }
    // RAFCON compat: spec 2.2 — as `rafcon_format::save_with`: state folders (with `core_data.json` or
    // legacy `meta.json`) that belong to no current child are deleted. The root folder's are the root
    // state's children: the staged folder has exactly them.
    for (name, ty) in to.entries()? {
        if ty != FileType::Directory || children.contains(&name) {
            continue;
        }
        if let Some(sub) = to.child(&name, false)?
            && (sub.has_file("core_data.json") || sub.has_file("meta.json"))
        {
            to.remove(&name)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_confined_to_the_allowed_folders() {
        let dir = tempfile::tempdir().unwrap();
        let root = std::fs::canonicalize(dir.path()).unwrap();
        std::fs::create_dir_all(root.join("m")).unwrap();
        let roots = vec![root.clone()];
        assert_eq!(confine(&roots, &root.join("m"), true).unwrap(), root.join("m"));
        assert_eq!(confine(&roots, Path::new("m"), true).unwrap(), root.join("m"), "relative to the first folder");
        assert_eq!(confine(&roots, &root.join("new/deeper"), false).unwrap(), root.join("new/deeper"));
        assert_eq!(confine(&roots, Path::new("/etc"), true).unwrap_err().code, ErrorCode::ForbiddenPath);
        assert_eq!(confine(&roots, &root.join("m/../../x"), false).unwrap_err().code, ErrorCode::ForbiddenPath);
        assert_eq!(confine(&roots, &root.join("nothing"), true).unwrap_err().code, ErrorCode::NotFound);
        assert_eq!(confine(&roots, Path::new("m\0x"), false).unwrap_err().code, ErrorCode::BadRequest);
        std::os::unix::fs::symlink("/etc", root.join("escape")).unwrap();
        assert_eq!(confine(&roots, &root.join("escape"), true).unwrap_err().code, ErrorCode::ForbiddenPath);
        std::os::unix::fs::symlink("/nonexistent-rafcon-target", root.join("dangling")).unwrap();
        assert!(confine(&roots, &root.join("dangling"), false).is_err(), "a dangling link is not a new path");
        assert_eq!(confine(&[], &root, true).unwrap_err().code, ErrorCode::ForbiddenPath);
    }

    #[test]
    fn a_folder_opened_for_writing_follows_no_link_below_its_allowed_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = std::fs::canonicalize(dir.path()).unwrap();
        let outside = tempfile::tempdir().unwrap();
        std::fs::create_dir(root.join("real")).unwrap();
        std::os::unix::fs::symlink(outside.path(), root.join("link")).unwrap();
        let roots = vec![root.clone()];
        assert!(Dir::open(&roots, &root.join("real/new/deeper"), true).is_ok(), "missing folders are made");
        assert!(root.join("real/new/deeper").is_dir());
        let err = Dir::open(&roots, &root.join("link/x"), true).map(|_| ()).unwrap_err();
        assert_eq!(err.code, ErrorCode::ForbiddenPath, "{}", err.message);
        assert!(err.message.contains("symbolic link"), "{}", err.message);
        let real = Dir::open(&roots, &root.join("real"), false).unwrap();
        std::os::unix::fs::symlink(outside.path().join("f"), root.join("real/f")).unwrap();
        assert_eq!(real.write_file(OsStr::new("f"), b"x").unwrap_err().code, ErrorCode::ForbiddenPath);
        assert!(!outside.path().join("f").exists(), "nothing was written outside");
    }
}
