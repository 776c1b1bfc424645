//! Helpers shared by the format tests: fixture paths, copying machines, comparing folders byte by byte.

#![allow(clippy::unwrap_used)]
#![allow(dead_code)]

use rafcon_format::{LibraryPaths, Loaded, Loader};
use std::path::{Path, PathBuf};

/// `testdata/` of the workspace.
pub fn testdata() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata")
}

/// A machine saved by RAFCON itself (see tools/make_rafcon_fixtures.py).
pub fn rafcon_saved(name: &str) -> PathBuf {
    testdata().join("rafcon_saved").join(name)
}

/// A loader with the fixtures mounted as library root `fixtures`, as `library_user` expects.
pub fn fixture_loader() -> Loader {
    let mut libs = LibraryPaths::new();
    libs.mount("fixtures", std::fs::canonicalize(testdata().join("rafcon_saved")).unwrap());
    Loader::new(libs)
}

pub fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        let to = dst.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to);
        } else {
            std::fs::copy(e.path(), to).unwrap();
        }
    }
}

/// Every file under `dir`, relative, sorted.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    fn rec(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                rec(base, &p, out);
            } else {
                out.push(p.strip_prefix(base).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    rec(dir, dir, &mut out);
    out.sort();
    out
}

/// Panics with the first differing file if the two folders are not byte-identical.
pub fn assert_same_tree(expected: &Path, actual: &Path) {
    let a = files(expected);
    let b = files(actual);
    assert_eq!(a, b, "the two folders hold different files");
    for f in a {
        let x = std::fs::read(expected.join(&f)).unwrap();
        let y = std::fs::read(actual.join(&f)).unwrap();
        assert!(
            x == y,
            "{} differs:\n--- expected\n{}\n--- actual\n{}",
            f.display(),
            String::from_utf8_lossy(&x),
            String::from_utf8_lossy(&y)
        );
    }
}

/// The codes of all diagnostics.
pub fn codes(l: &Loaded) -> Vec<String> {
    l.diagnostics.iter().map(|d| d.code.clone()).collect()
}

/// The diagnostic with `code`, or a panic listing what was found.
pub fn find<'a>(l: &'a Loaded, code: &str) -> &'a rafcon_model::Diagnostic {
    l.diagnostics
        .iter()
        .find(|d| d.code == code)
        .unwrap_or_else(|| panic!("no {code} diagnostic; got {:#?}", l.diagnostics))
}

/// A writable copy of the counting-loop fixture.
pub fn counting_loop_copy() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("counting_loop");
    copy_dir(&rafcon_saved("counting_loop"), &m);
    (dir, m)
}

/// Replaces the first `from` in the file by `to` (which must be there).
pub fn edit_file(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} does not contain {from:?}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}
