//! `rafcon validate DIR`: every diagnostic of loading and checking a machine, and every `script.py`
//! compiled by the embedded Python (a syntax error is an error naming file and line; `rafcon run` still
//! runs the machine and only that state fails, as in RAFCON).

use crate::machine_args::LibraryArgs;
use rafcon_format::Loaded;
use rafcon_model::{Diagnostic, Element, Severity, State, StatePath};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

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
    let scripts = script_diagnostics(&loaded);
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

/// Every script of the machine (library contents included) that does not compile, as an error; one
/// warning if Python cannot be started.
fn script_diagnostics(loaded: &Loaded) -> Vec<Diagnostic> {
    let Some(sm) = &loaded.machine else { return Vec::new() };
    let mut scripts = Vec::new();
    collect_scripts(&sm.root, StatePath::root(sm.root.id.clone()), &mut scripts);
    let mut out = Vec::new();
    // The same text compiles the same: chains of thousands of states share a few scripts.
    let mut known: HashMap<Arc<str>, Option<rafcon_python::CompileError>> = HashMap::new();
    for (path, source) in scripts {
        let file = loaded.folders.get(&path).map(|f| f.join("script.py"));
        let result = match known.get(&source) {
            Some(r) => r.clone(),
            None => {
                let name = file.as_ref().map_or_else(|| format!("<script of {path}>"), |f| f.display().to_string());
                match rafcon_python::compile_error(&source, &name) {
                    Ok(r) => {
                        known.insert(source.clone(), r.clone());
                        r
                    }
                    Err(e) => {
                        out.push(Diagnostic::warning(
                            "python-unavailable",
                            format!("the scripts were not compiled: {e}"),
                        ));
                        return out;
                    }
                }
            }
        };
        if let Some(e) = result {
            let state =
                sm.state(&path).map(|s| format!("{} ({:?})", s.id, s.name)).unwrap_or_else(|_| path.to_string());
            let mut d = Diagnostic::error(
                "script-syntax-error",
                format!(
                    "script.py of state {state} does not compile: {} (line {}, column {})",
                    e.message, e.line, e.column
                ),
            )
            .at(&path)
            .on(Element::Script);
            d.state_names = Some(sm.names_of(&path));
            if let Some(f) = file {
                d = d.in_file(f);
            }
            out.push(d);
        }
    }
    out
}

fn collect_scripts(state: &State, path: StatePath, out: &mut Vec<(StatePath, Arc<str>)>) {
    if let Some(s) = state.script() {
        out.push((path.clone(), s.clone()));
    }
    for child in state.children() {
        collect_scripts(child, path.child(&child.id), out);
    }
    if let Some(content) = state.library().and_then(|l| l.content.as_ref()) {
        collect_scripts(content, path.child(&content.id), out);
    }
}
