//! `rafcon tree DIR`: the hierarchy, one line per state — name, id, type, outcomes and ports.

use crate::machine_args::LibraryArgs;
use rafcon_model::{DataPort, State, StateKind, StateType};
use std::fmt::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The state machine folder.
    pub dir: PathBuf,
    #[command(flatten)]
    pub libs: LibraryArgs,
    /// Also show the content of library states.
    #[arg(long)]
    pub libraries: bool,
    /// Show only this many levels below the root.
    #[arg(long, value_name = "N")]
    pub depth: Option<usize>,
    /// Print the whole machine as JSON, in the form the server protocol uses (docs/protocol.md).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> u8 {
    let setup = match args.libs.setup() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rafcon tree: {e}");
            return 2;
        }
    };
    let loaded = setup.load(&args.dir);
    for d in loaded.diagnostics.iter().filter(|d| d.is_error()) {
        eprintln!("{d}");
    }
    let Some(sm) = &loaded.machine else {
        eprintln!("rafcon tree: {} could not be loaded", args.dir.display());
        return if loaded.diagnostics.iter().any(|d| d.code == "folder-unreadable") { 2 } else { 1 };
    };
    if args.json {
        return match serde_json::to_string(sm) {
            Ok(s) => {
                crate::output::println(&s);
                if loaded.has_errors() { 1 } else { 0 }
            }
            Err(e) => {
                eprintln!("rafcon tree: {e}");
                1
            }
        };
    }
    let mut out = String::new();
    let opts = Opts { libraries: args.libraries, depth: args.depth.unwrap_or(usize::MAX) };
    line(&sm.root, false, &mut out);
    let mut shown = Shown { states: 1, levels: 1, in_libraries: 0 };
    children(&sm.root, "", 0, false, &opts, &mut out, &mut shown);
    // The summary counts the lines above: library contents with --libraries, only the levels of --depth.
    let (count, depth) = stats(&sm.root, 0);
    let _ = write!(out, "\n{} states, {} levels", shown.states, shown.levels);
    if shown.in_libraries > 0 {
        let _ = write!(out, " ({} of them in library contents)", shown.in_libraries);
    }
    if shown.states - shown.in_libraries < count {
        let _ = write!(out, "; the machine has {count} states in {depth} levels");
    }
    out.push('\n');
    crate::output::print(&out);
    if loaded.has_errors() { 1 } else { 0 }
}

struct Opts {
    libraries: bool,
    depth: usize,
}

/// What the tree printed: states (lines), levels, and how many of the states are inside library contents.
struct Shown {
    states: usize,
    levels: usize,
    in_libraries: usize,
}

fn stats(s: &State, level: usize) -> (usize, usize) {
    let mut count = 1;
    let mut depth = level + 1;
    for c in s.children() {
        let (n, d) = stats(c, level + 1);
        count += n;
        depth = depth.max(d);
    }
    (count, depth)
}

fn ports(label: &str, ports: &rafcon_model::IdMap<rafcon_model::DataPortId, DataPort>, out: &mut String) {
    if ports.is_empty() {
        return;
    }
    let list: Vec<String> = ports
        .values()
        .map(|p| {
            if p.default_value.is_none() {
                format!("{}:{}", p.name, p.data_type)
            } else {
                format!("{}:{}={}", p.name, p.data_type, p.default_value.repr())
            }
        })
        .collect();
    let _ = write!(out, "  {label} {}", list.join(", "));
}

fn line(s: &State, is_start: bool, out: &mut String) {
    let _ = write!(out, "{}{} [{}] {}", if is_start { "▶ " } else { "" }, s.name, s.id, s.state_type().class_name());
    if let StateKind::Library(l) = &s.kind {
        let _ = write!(out, " → {}{}", l.reference(), if l.content.is_none() { " (missing)" } else { "" });
    }
    let outcomes: Vec<String> =
        s.outcomes.values().filter(|o| !o.id.is_reserved()).map(|o| format!("{}({})", o.name, o.id)).collect();
    if !outcomes.is_empty() {
        let _ = write!(out, "  outcomes {}", outcomes.join(", "));
    }
    ports("in", &s.input_data_ports, out);
    ports("out", &s.output_data_ports, out);
    if let Some(sv) = s.scoped_variables() {
        ports("scoped", sv, out);
    }
    out.push('\n');
}

fn children(s: &State, prefix: &str, level: usize, in_library: bool, opts: &Opts, out: &mut String, shown: &mut Shown) {
    if level >= opts.depth {
        return;
    }
    let start = s.container().and_then(|c| c.start_transition()).and_then(|t| t.to_state.clone());
    let mut kids: Vec<&State> = s.children().map(|c| &**c).collect();
    let mut content = None;
    if opts.libraries
        && let Some(c) = s.library().and_then(|l| l.content.as_ref())
    {
        kids.push(c);
        content = Some(&c.id);
    }
    // The decider is shown last, the start state first: the order in which a reader follows the machine.
    kids.sort_by_key(|c| (c.state_type() == StateType::Decider, Some(&c.id) != start.as_ref()));
    for (i, c) in kids.iter().enumerate() {
        let last = i + 1 == kids.len();
        let _ = write!(out, "{prefix}{}", if last { "└── " } else { "├── " });
        line(c, Some(&c.id) == start.as_ref(), out);
        let inside = in_library || content == Some(&c.id);
        shown.states += 1;
        shown.levels = shown.levels.max(level + 2);
        shown.in_libraries += usize::from(inside);
        let next = format!("{prefix}{}", if last { "    " } else { "│   " });
        children(c, &next, level + 1, inside, opts, out, shown);
    }
}
