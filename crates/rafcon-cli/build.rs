//! The `rafcon` binary embeds Python: link it with an rpath to the libpython it was built against, so it
//! runs without LD_LIBRARY_PATH (a dependency's link arguments do not reach this package's binaries).

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
