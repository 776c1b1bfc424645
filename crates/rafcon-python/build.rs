//! Links the embedded Python so that the binary finds it without environment variables: an rpath to the
//! libpython PyO3 built against, and the interpreter's path for `program_name` (see src/init.rs).

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    let cfg = pyo3_build_config::get();
    if let Some(exe) = cfg.executable() {
        println!("cargo:rustc-env=RAFCON_EMBED_PYTHON_EXE={exe}");
    }
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
