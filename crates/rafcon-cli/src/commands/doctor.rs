//! `rafcon doctor` and `rafcon --version`: which Python runs the scripts — the embedded interpreter, the
//! user's virtual environment, the `site-packages` imported from — and whether RAFCON itself is there.

use rafcon_python::{PythonReport, VenvUse};

#[derive(clap::Args)]
pub struct Args {
    /// Print one JSON object instead of lines.
    #[arg(long)]
    pub json: bool,
}

fn venv_line(r: &PythonReport) -> String {
    match &r.environment.venv {
        None => "none (the embedded interpreter's own packages)".to_string(),
        Some(v) => {
            let how = match v.used {
                Some(VenvUse::AsInterpreter) => "used as the interpreter",
                Some(VenvUse::SitePackages) => "its site-packages added (a venv of another Python installation)",
                None => "NOT USED",
            };
            format!(
                "{} (from {}; Python {}; {how})",
                v.root.display(),
                v.source.describe(),
                v.version.as_deref().unwrap_or("?")
            )
        }
    }
}

/// `rafcon --version`: the version, the interpreter and the site-packages.
pub fn version() -> u8 {
    crate::output::println(&format!("rafcon {}", env!("CARGO_PKG_VERSION")));
    match rafcon_python::report() {
        Ok(r) => {
            crate::output::println(&format!("Python {} ({})", r.version, r.executable));
            crate::output::println(&format!("site-packages: {}", r.site_packages.join(", ")));
            if let Some(w) = &r.environment.warning {
                crate::output::println(&format!("warning: {w}"));
            }
            0
        }
        Err(e) => {
            crate::output::println(&format!("Python: cannot be started ({e})"));
            1
        }
    }
}

pub fn run(args: Args) -> u8 {
    let r = match rafcon_python::report() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("rafcon doctor: the embedded Python ({}) cannot be started: {e}", rafcon_python::build_python());
            return 1;
        }
    };
    let rafcon_line = match &r.rafcon_installed {
        Some(found) => format!("{found}: not used, scripts import rafcon-rs's own rafcon modules (docs/scripts.md)"),
        None => "not installed (not needed: rafcon-rs has its own rafcon modules for scripts)".to_string(),
    };
    if args.json {
        let v = serde_json::json!({
            "rafcon": env!("CARGO_PKG_VERSION"),
            "python": r.version,
            "embedded_interpreter": rafcon_python::build_python(),
            "executable": r.executable,
            "prefix": r.prefix,
            "base_prefix": r.base_prefix,
            "virtual_env": r.environment.venv.as_ref().map(|v| v.root.display().to_string()),
            "virtual_env_used": r.environment.venv.as_ref().is_some_and(|v| v.used.is_some()),
            "site_packages": r.site_packages,
            "rafcon_installed": r.rafcon_installed,
            "warning": r.environment.warning,
        });
        crate::output::println(&v.to_string());
    } else {
        let lines = [
            format!("rafcon-rs:        {}", env!("CARGO_PKG_VERSION")),
            format!("Python:           {}", r.version),
            format!("embedded:         {} (Python {})", rafcon_python::build_python(), rafcon_python::build_version()),
            format!("virtual env:      {}", venv_line(&r)),
            format!("sys.prefix:       {}", r.prefix),
            format!("sys.base_prefix:  {}", r.base_prefix),
            format!(
                "site-packages:    {}",
                if r.site_packages.is_empty() { "none".into() } else { r.site_packages.join("\n                  ") }
            ),
            format!("RAFCON:           {rafcon_line}"),
        ];
        for l in lines {
            crate::output::println(&l);
        }
        if let Some(w) = &r.environment.warning {
            crate::output::println(&format!("warning: {w}"));
        }
    }
    u8::from(r.environment.warning.is_some())
}
