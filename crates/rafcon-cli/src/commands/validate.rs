//! `rafcon validate DIR`: every diagnostic of loading and checking a machine, and every `script.py`
//! compiled by the embedded Python (a syntax error is an error naming file and line; `rafcon run` still
//! runs the machine and only that state fails, as in RAFCON).

use crate::machine_args::LibraryArgs;
use rafcon_model::{Diagnostic, Severity};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The state machine folder.
    pub dir: PathBuf,
    #[command(flatten)]
    pub libs: LibraryArgs,
    /// Print one JSON array of {severity, code, message, file, state_path, state_names} on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Exit code for unusable input: bad options, or no machine to check at all (no folder, no
/// `statemachine.json`, or one that is not a JSON object).
pub const EXIT_UNUSABLE: u8 = 2;

pub fn run(args: Args) -> u8 {
    let setup = match args.libs.setup() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rafcon validate: {e}");
            return EXIT_UNUSABLE;
        }
    };
    let mut loaded = setup.load(&args.dir);
    let scripts = match &loaded.machine {
        Some(sm) => rafcon_python::script_diagnostics(sm, &loaded.folders),
        None => Vec::new(),
    };
    loaded.diagnostics.extend(scripts);
    let unusable = !loaded.machine_found;
    if args.json {
        match serde_json::to_string_pretty(&loaded.diagnostics) {
            Ok(s) => crate::output::println(&s),
            Err(e) => eprintln!("rafcon validate: {e}"),
        }
    } else {
        print_human(&loaded.diagnostics);
        let errors = loaded.diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
        let warnings = loaded.diagnostics.len() - errors;
        let states = loaded.machine.as_ref().map_or(0, |m| m.count_states());
        let verdict = if errors == 0 { "valid" } else { "invalid" };
        crate::output::println(&format!(
            "{}: {verdict} ({states} states, {errors} error{}, {warnings} warning{})",
            args.dir.display(),
            if errors == 1 { "" } else { "s" },
            if warnings == 1 { "" } else { "s" }
        ));
    }
    if unusable {
        EXIT_UNUSABLE
    } else if loaded.has_errors() {
        1
    } else {
        0
    }
}

pub fn print_human(diags: &[Diagnostic]) {
    for d in diags {
        crate::output::println(&format!("{d}"));
    }
}
