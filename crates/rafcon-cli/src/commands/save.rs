//! `rafcon save SRC DEST`: load a machine in any supported layout and write it in the current one.

use crate::machine_args::LibraryArgs;
use rafcon_format::SaveOptions;
use rafcon_model::Diagnostic;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The state machine folder to read.
    pub src: PathBuf,
    /// Where to write it. Must not exist, be empty, or hold a state machine (whose obsolete state folders
    /// are then removed, as RAFCON does).
    pub dest: PathBuf,
    #[command(flatten)]
    pub libs: LibraryArgs,
    /// Save even if the machine has errors.
    #[arg(long)]
    pub force: bool,
}

/// Whether saving despite the error `d` loses nothing: a library state whose library cannot be found or
/// loaded keeps its reference (and the outcomes and runtime values of its file) byte for byte, and the
/// problems inside a library are in files the machine does not write.
fn keeps_everything(d: &Diagnostic, machine_dir: &Path) -> bool {
    matches!(d.code.as_str(), "library-missing" | "library-cycle")
        || d.file.as_ref().is_some_and(|f| !f.starts_with(machine_dir))
}

pub fn run(args: Args) -> u8 {
    let setup = match args.libs.setup() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rafcon save: {e}");
            return 2;
        }
    };
    let loaded = setup.load(&args.src);
    for d in loaded.diagnostics.iter().filter(|d| d.is_error() || args.force) {
        eprintln!("{d}");
    }
    let Some(sm) = &loaded.machine else {
        eprintln!("rafcon save: {} could not be loaded", args.src.display());
        return 1;
    };
    let blocking = loaded.diagnostics.iter().filter(|d| d.is_error() && !keeps_everything(d, &loaded.dir)).count();
    if blocking > 0 && !args.force {
        eprintln!("rafcon save: {} has errors; nothing written (use --force to save anyway)", args.src.display());
        return 1;
    }
    for d in loaded.diagnostics.iter().filter(|d| d.code == "library-missing") {
        let Some(path) = &d.state_path else { continue };
        let Some(lib) = sm.state(path).ok().and_then(|s| s.library()) else { continue };
        let state = d.state_names.clone().unwrap_or_else(|| path.to_string());
        eprintln!(
            "rafcon save: warning: library {} of state {state:?} was not found; its reference is saved as it was",
            lib.reference()
        );
    }
    if args.dest.exists() {
        let occupied = std::fs::read_dir(&args.dest).map(|mut d| d.next().is_some()).unwrap_or(true);
        if occupied && !args.dest.join("statemachine.json").is_file() {
            eprintln!(
                "rafcon save: {} exists and is not a state machine folder; refusing to write into it",
                args.dest.display()
            );
            return 2;
        }
    }
    match rafcon_format::save_with(sm, &args.dest, SaveOptions::from(&setup.config)) {
        Ok(()) => {
            crate::output::println(&format!("saved {} states to {}", sm.count_states(), args.dest.display()));
            0
        }
        Err(e) => {
            eprintln!("rafcon save: {e}");
            1
        }
    }
}
