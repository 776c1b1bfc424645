//! The options every command that opens a machine shares: the folder, `--config` and `--library-path`,
//! and how they become a loader with RAFCON's library roots.

use clap::Args;
use rafcon_format::{Config, LibraryPaths, Loaded, Loader};
use rafcon_model::Diagnostic;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct LibraryArgs {
    /// RAFCON config.yaml (or its folder) whose LIBRARY_PATHS mount library roots.
    /// Default: ~/.config/rafcon/config.yaml if it exists.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Mount a library root, like an entry of LIBRARY_PATHS (repeatable; overrides the config and
    /// RAFCON_LIBRARY_PATH for the same NAME).
    #[arg(long = "library-path", value_name = "NAME=DIR", value_parser = parse_library_path)]
    pub library_paths: Vec<(String, PathBuf)>,
}

fn parse_library_path(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((name, dir)) if !name.is_empty() && !dir.is_empty() && !name.contains('/') => {
            Ok((name.to_string(), PathBuf::from(dir)))
        }
        _ => Err(format!("expected NAME=DIR (a root key without '/' and a folder), got {s:?}")),
    }
}

/// A loader set up from the options, with the problems found in the config and library roots.
pub struct Setup {
    pub loader: Loader,
    pub config: Config,
    pub diagnostics: Vec<Diagnostic>,
}

impl LibraryArgs {
    /// Reads the config and mounts the library roots. Errors in an explicitly given config are fatal.
    pub fn setup(&self) -> Result<Setup, String> {
        let mut diagnostics = Vec::new();
        let config_file = self.config.clone().or_else(Config::default_location);
        let config = match &config_file {
            Some(f) => match Config::load(f) {
                Ok((c, d)) => {
                    diagnostics.extend(d);
                    c
                }
                Err(e) if self.config.is_some() => return Err(e.to_string()),
                Err(e) => {
                    diagnostics.push(Diagnostic::warning("config-invalid", format!("{e}; ignored")));
                    Config::default()
                }
            },
            None => Config::default(),
        };
        let env = std::env::var("RAFCON_LIBRARY_PATH").ok();
        let (libs, d) = LibraryPaths::from_sources(Some(&config), env.as_deref(), &self.library_paths);
        diagnostics.extend(d);
        Ok(Setup { loader: Loader::new(libs).with_recovery_mode(config.library_recovery_mode), config, diagnostics })
    }
}

impl Setup {
    /// Loads a machine; the setup's own diagnostics come first.
    pub fn load(&self, dir: &std::path::Path) -> Loaded {
        let mut loaded = self.loader.load(dir);
        let mut all = self.diagnostics.clone();
        all.append(&mut loaded.diagnostics);
        loaded.diagnostics = all;
        loaded
    }
}

/// A machine loaded to be run, with the setup it was loaded with.
pub struct Runnable {
    pub setup: Setup,
    pub loaded: Loaded,
    pub machine: rafcon_model::StateMachine,
}

impl LibraryArgs {
    /// Loads `dir` to run it (`rafcon run`, `rafcon debug`): diagnostics on stderr (warnings only when
    /// `warnings`), and refused (the message says why, prefixed with `command`) if it has errors.
    pub fn load_runnable(&self, dir: &std::path::Path, warnings: bool, command: &str) -> Result<Runnable, String> {
        let setup = self.setup().map_err(|e| format!("{command}: {e}"))?;
        let loaded = setup.load(dir);
        for d in &loaded.diagnostics {
            if d.is_error() || warnings {
                eprintln!("{d}");
            }
        }
        match loaded.machine.clone().filter(|_| !loaded.has_errors()) {
            Some(machine) => Ok(Runnable { setup, loaded, machine }),
            None => Err(format!("{command}: {} cannot be run: it has errors", dir.display())),
        }
    }
}
