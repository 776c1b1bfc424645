//! Links the embedded Python so that the binary finds it without environment variables: an rpath to the
//! libpython PyO3 built against, and the interpreter's path and version for `program_name` and the
//! environment checks (see src/init.rs, src/env.rs). Embeds the Python sources of `python/rafcon_rs`
//! (the `rafcon.*` modules scripts import) as a table of `include_str!`s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    // `Py_LIMITED_API` and the version cfgs, for the parts that differ in the extension's abi3 build.
    pyo3_build_config::use_pyo3_cfgs();
    let cfg = pyo3_build_config::get();
    if let Some(exe) = cfg.executable() {
        println!("cargo:rustc-env=RAFCON_EMBED_PYTHON_EXE={exe}");
    }
    println!("cargo:rustc-env=RAFCON_EMBED_PYTHON_VERSION={}.{}", cfg.version().major, cfg.version().minor);
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
    embed_python_sources();
}

/// Writes `$OUT_DIR/python_sources.rs`: `SOURCES`, (path inside the package tree, text) of every `.py`
/// file under `python/`, sorted by path.
fn embed_python_sources() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = manifest.join("../../python");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut files = Vec::new();
    collect(&root, &root, &mut files);
    files.sort();
    let mut out = String::from("/// The embedded Python sources: (path under `python/`, text).\n");
    out.push_str("pub static SOURCES: &[(&str, &str)] = &[\n");
    for (rel, path) in &files {
        println!("cargo:rerun-if-changed={}", path.display());
        let _ = writeln!(out, "    ({rel:?}, include_str!({:?})),", path.display().to_string());
    }
    out.push_str("];\n");
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("python_sources.rs");
    std::fs::write(&dest, out).expect("OUT_DIR is writable");
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let path = e.path();
        if path.is_dir() {
            // `rafcon_rs/libraries` links to the generic libraries (machines, not the package's modules).
            if path.file_name().is_some_and(|n| n != "__pycache__" && n != "libraries") {
                collect(root, &path, out);
            }
        } else if path.extension().is_some_and(|x| x == "py")
            && let Ok(rel) = path.strip_prefix(root)
        {
            let rel = rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/");
            out.push((rel, path));
        }
    }
}
