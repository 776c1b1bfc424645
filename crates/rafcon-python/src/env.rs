//! Which Python environment scripts import from, decided before the interpreter starts: the user's
//! virtual environment as RAFCON would see it (`VIRTUAL_ENV`, or the `python3` first on `PATH` when it
//! lives in a venv), else the interpreter rafcon-rs was built against. A venv of another Python version
//! cannot be used by the embedded interpreter: that is a warning naming both, never a silent fallback.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The interpreter PyO3 was built against (`sys.executable` of the build).
pub fn build_python() -> &'static str {
    option_env!("RAFCON_EMBED_PYTHON_EXE").unwrap_or("python3")
}

/// `major.minor` of the embedded interpreter.
pub fn build_version() -> &'static str {
    option_env!("RAFCON_EMBED_PYTHON_VERSION").unwrap_or("3")
}

/// How the venv was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VenvSource {
    /// The `VIRTUAL_ENV` environment variable (an activated venv).
    VirtualEnvVariable,
    /// The `python3` first on `PATH` is a venv's.
    PathPython,
}

impl VenvSource {
    pub fn describe(self) -> &'static str {
        match self {
            VenvSource::VirtualEnvVariable => "VIRTUAL_ENV",
            VenvSource::PathPython => "the python3 first on PATH",
        }
    }
}

/// How the embedded interpreter uses the venv.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VenvUse {
    /// A venv of the embedded interpreter: started as the venv's `python` (sys.prefix is the venv),
    /// exactly as the venv's own interpreter starts.
    AsInterpreter,
    /// A venv of another installation of the same Python version: its `site-packages` are added to the
    /// embedded interpreter's path (the standard library stays the embedded one's).
    SitePackages,
}

/// A virtual environment found in the process environment.
#[derive(Clone, Debug)]
pub struct Venv {
    pub root: PathBuf,
    pub source: VenvSource,
    /// `version` of its `pyvenv.cfg` (e.g. `3.11.7`).
    pub version: Option<String>,
    /// `home` of its `pyvenv.cfg`: the folder of the interpreter it was made from.
    pub home: Option<PathBuf>,
    pub include_system_site_packages: bool,
    /// How it is used; `None`: it cannot be (see [`PythonEnvironment::warning`]).
    pub used: Option<VenvUse>,
}

impl Venv {
    /// The venv's interpreter (`bin/python3`, `bin/python`).
    pub fn python(&self) -> PathBuf {
        for name in ["python3", "python"] {
            let p = self.root.join("bin").join(name);
            if p.exists() {
                return p;
            }
        }
        self.root.join("bin").join("python3")
    }

    /// `lib/python<major.minor>/site-packages` of the venv.
    pub fn site_packages(&self) -> PathBuf {
        self.root.join("lib").join(format!("python{}", build_version())).join("site-packages")
    }
}

/// The environment scripts import from.
#[derive(Clone, Debug)]
pub struct PythonEnvironment {
    /// The interpreter rafcon-rs is built against (its shared library is what runs).
    pub embedded: &'static str,
    pub embedded_version: &'static str,
    pub venv: Option<Venv>,
    /// Why a venv found is not used, naming both Python versions.
    pub warning: Option<String>,
}

impl PythonEnvironment {
    /// What `program_name` the interpreter starts with.
    pub fn program_name(&self) -> PathBuf {
        match &self.venv {
            Some(v) if v.used == Some(VenvUse::AsInterpreter) => v.python(),
            _ => PathBuf::from(self.embedded),
        }
    }
}

/// The environment of this process, decided once.
pub fn environment() -> &'static PythonEnvironment {
    static ENV: OnceLock<PythonEnvironment> = OnceLock::new();
    ENV.get_or_init(|| {
        detect(
            std::env::var_os("VIRTUAL_ENV").map(PathBuf::from),
            std::env::var_os("PATH"),
            Path::new(build_python()),
            build_version(),
        )
    })
}

/// Decides the environment from `VIRTUAL_ENV`, `PATH` and the embedded interpreter (`embedded`, version
/// `major.minor`).
pub fn detect(
    virtual_env: Option<PathBuf>,
    path: Option<std::ffi::OsString>,
    embedded: &Path,
    embedded_version: &'static str,
) -> PythonEnvironment {
    let mut env = PythonEnvironment { embedded: build_python(), embedded_version, venv: None, warning: None };
    let found = match virtual_env.filter(|v| !v.as_os_str().is_empty()) {
        Some(root) => Some((root, VenvSource::VirtualEnvVariable)),
        None => path_python_venv(path).map(|root| (root, VenvSource::PathPython)),
    };
    let Some((root, source)) = found else { return env };
    let cfg = match std::fs::read_to_string(root.join("pyvenv.cfg")) {
        Ok(text) => text,
        Err(_) => {
            if source == VenvSource::VirtualEnvVariable {
                env.warning = Some(format!(
                    "VIRTUAL_ENV is {}, which is not a virtual environment (no pyvenv.cfg): scripts import from \
                     the embedded Python {embedded_version} ({}) only",
                    root.display(),
                    embedded.display()
                ));
            }
            return env;
        }
    };
    let value = |key: &str| {
        cfg.lines().find_map(|l| {
            let (k, v) = l.split_once('=')?;
            (k.trim() == key).then(|| v.trim().to_string())
        })
    };
    let version = value("version").or_else(|| value("version_info"));
    let home = value("home").map(PathBuf::from);
    let include_system_site_packages = value("include-system-site-packages").is_some_and(|v| v == "true");
    let minor = version.as_deref().map(|v| v.split('.').take(2).collect::<Vec<_>>().join("."));
    let same_version = minor.as_deref() == Some(embedded_version);
    let same_base = match (&home, embedded.parent()) {
        (Some(h), Some(e)) => same_dir(h, e),
        _ => false,
    };
    let used = if same_version && same_base {
        Some(VenvUse::AsInterpreter)
    } else if same_version {
        Some(VenvUse::SitePackages)
    } else {
        env.warning = Some(format!(
            "the virtual environment {} ({}) is made with Python {}, but rafcon-rs embeds Python \
             {embedded_version} ({}): its packages cannot be imported by scripts. Create the venv with Python \
             {embedded_version} (`{} -m venv DIR`), or build rafcon-rs against the venv's Python \
             (PYO3_PYTHON=DIR/bin/python cargo build)",
            root.display(),
            source.describe(),
            version.as_deref().unwrap_or("of unknown version"),
            embedded.display(),
            embedded.display(),
        ));
        None
    };
    env.venv = Some(Venv { root, source, version, home, include_system_site_packages, used });
    env
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// The venv whose `bin/python3` is the first `python3` on `PATH`, if it is one.
fn path_python_venv(path: Option<std::ffi::OsString>) -> Option<PathBuf> {
    let path = path?;
    let first = std::env::split_paths(&path).map(|d| d.join("python3")).find(|p| p.is_file())?;
    let root = first.parent()?.parent()?;
    root.join("pyvenv.cfg").is_file().then(|| root.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn venv(dir: &Path, version: &str, home: &Path) -> PathBuf {
        let root = dir.join(format!("venv-{version}"));
        std::fs::create_dir_all(root.join("bin")).unwrap();
        std::fs::write(root.join("bin/python3"), "").unwrap();
        std::fs::write(
            root.join("pyvenv.cfg"),
            format!("home = {}\ninclude-system-site-packages = false\nversion = {version}\n", home.display()),
        )
        .unwrap();
        root
    }

    #[test]
    fn a_venv_of_the_embedded_interpreter_becomes_the_interpreter() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("base/bin");
        std::fs::create_dir_all(&base).unwrap();
        let root = venv(dir.path(), "3.11.7", &base);
        let env = detect(Some(root.clone()), None, &base.join("python3.11"), "3.11");
        let v = env.venv.as_ref().unwrap();
        assert_eq!(v.used, Some(VenvUse::AsInterpreter));
        assert_eq!(env.program_name(), root.join("bin/python3"));
        assert!(env.warning.is_none());
    }

    #[test]
    fn a_venv_of_another_python_version_is_a_warning_naming_both() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("base/bin");
        std::fs::create_dir_all(&base).unwrap();
        let root = venv(dir.path(), "3.12.1", &base);
        let env = detect(Some(root), None, &base.join("python3.11"), "3.11");
        assert_eq!(env.venv.as_ref().unwrap().used, None);
        let w = env.warning.unwrap();
        assert!(w.contains("3.12.1") && w.contains("3.11"), "{w}");
    }

    #[test]
    fn the_python3_on_path_counts_when_it_is_a_venvs_and_same_version_of_another_base_adds_site_packages() {
        let dir = tempfile::tempdir().unwrap();
        let other = dir.path().join("other/bin");
        std::fs::create_dir_all(&other).unwrap();
        let root = venv(dir.path(), "3.11.2", &other);
        let path = std::env::join_paths([root.join("bin")]).unwrap();
        let env = detect(None, Some(path), Path::new("/nonexistent/bin/python3.11"), "3.11");
        assert_eq!(env.venv.as_ref().unwrap().source, VenvSource::PathPython);
        assert_eq!(env.venv.as_ref().unwrap().used, Some(VenvUse::SitePackages));
        let plain = std::env::join_paths([other]).unwrap();
        assert!(detect(None, Some(plain), Path::new("/x/python3"), "3.11").venv.is_none());
    }
}

/// What the running interpreter reports about itself (`rafcon --version`, `rafcon doctor`).
#[derive(Clone, Debug)]
pub struct PythonReport {
    pub environment: &'static PythonEnvironment,
    /// `sys.version` (first line).
    pub version: String,
    pub executable: String,
    pub prefix: String,
    pub base_prefix: String,
    /// The `site-packages` folders on `sys.path`, in import order.
    pub site_packages: Vec<String>,
    /// The real RAFCON found in the environment (its version and folder): scripts still import rafcon-rs's
    /// own `rafcon` modules.
    pub rafcon_installed: Option<String>,
}

const REPORT: &str = r#"
import importlib.machinery, sys
site = [p for p in sys.path if p.rstrip('/').endswith(('site-packages', 'dist-packages'))]
spec = importlib.machinery.PathFinder.find_spec('rafcon')
rafcon = None
if spec is not None:
    try:
        import importlib.metadata
        rafcon = 'RAFCON %s in %s' % (importlib.metadata.version('rafcon'), list(spec.submodule_search_locations or [spec.origin])[0])
    except Exception:
        rafcon = 'RAFCON in %s' % (spec.origin,)
result = (sys.version.split('\n')[0], sys.executable, sys.prefix, sys.base_prefix, site, rafcon)
"#;

/// Asks the running interpreter about its environment ([`report`](crate::report) starts it first).
pub(crate) fn ask(py: pyo3::Python<'_>) -> pyo3::PyResult<PythonReport> {
    use pyo3::prelude::*;
    let globals = pyo3::types::PyDict::new(py);
    let code = std::ffi::CString::new(REPORT).map_err(crate::errors::value_error)?;
    py.run(&code, Some(&globals), None)?;
    let (version, executable, prefix, base_prefix, site_packages, rafcon_installed) =
        globals.get_item("result")?.ok_or_else(|| crate::errors::value_error("no report"))?.extract()?;
    Ok(PythonReport {
        environment: environment(),
        version,
        executable,
        prefix,
        base_prefix,
        site_packages,
        rafcon_installed,
    })
}
