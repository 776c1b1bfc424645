//! The extension module `rafcon_rs._native` of the Python package (pyproject.toml, built by maturin): the
//! object model and API of crates/rafcon-python registered into the importing interpreter, and the whole
//! `rafcon` command as [`cli_main`], which the package's `rafcon` entry point calls with `sys.argv`.

use pyo3::prelude::*;

// The same allocator as the binary: loading and building large machines allocate many small objects.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Runs the `rafcon` command `argv` (`argv[0]` is the program name) in this Python and returns its exit
/// status. The interpreter lock is released while the command runs; scripts take it as they run.
#[pyfunction]
fn cli_main(py: Python<'_>, argv: Vec<String>) -> u8 {
    rafcon_python::set_command_mode();
    py.detach(|| rafcon_cli::main(argv))
}

#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    rafcon_python::extension_module(m)?;
    m.add_function(pyo3::wrap_pyfunction!(cli_main, m)?)?;
    Ok(())
}
