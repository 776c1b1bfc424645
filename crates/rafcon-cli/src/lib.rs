//! The `rafcon` command line as a library: [`main`] runs one command from its arguments. The `rafcon`
//! binary (src/main.rs) calls it, and so does the Python package's `rafcon` command (crates/rafcon-py),
//! inside the Python that runs it.

/// std's `eprintln!` panics when stderr is a closed pipe (`rafcon run 2>&1 | head`); this one, which
/// shadows it in the whole crate, drops the line instead: a message nobody reads must not end a run.
macro_rules! eprintln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod commands;
mod dialogs;
mod execution;
mod machine_args;
mod output;

use clap::{Parser, Subcommand};
use std::ffi::OsString;

unsafe extern "C" {
    /// mimalloc's "collect freed memory" (part of the linked allocator).
    fn mi_collect(force: bool);
}

/// Tidies the memory loading freed before a run. Not forced: a forced collect hands the freed pages back
/// to the system, and the run then faults fresh ones in (2,200 page faults on chain-10000, about 20 % of
/// its time); unforced, the run reuses them and the peak grows by a few MB.
pub fn release_freed_memory() {
    // SAFETY: mimalloc's collect has no preconditions; it only touches the allocator's own state.
    unsafe { mi_collect(false) }
}

#[derive(Parser)]
#[command(
    name = "rafcon",
    disable_version_flag = true,
    about = "RAFCON state machines: validate, inspect, convert, run, debug, serve"
)]
struct Cli {
    /// Print the version and the Python interpreter and site-packages scripts import from.
    #[arg(short = 'V', long)]
    version: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Check a state machine: RAFCON's rules plus unreachable states, blocking outcomes, type holes,
    /// missing libraries and scripts. Exit 0 = valid (warnings allowed), 1 = errors, 2 = unusable input.
    Validate(commands::validate::Args),
    /// Print the state hierarchy as an indented tree.
    Tree(commands::tree::Args),
    /// Load a machine (any supported layout) and write it in the current format.
    Save(commands::save::Args),
    /// Run a state machine to its end with its Python scripts. Exit 0 = ended on an outcome >= 0,
    /// 1 = aborted, 2 = preempted (also after Ctrl-C), 3 = cannot be loaded or invalid.
    Run(commands::run::Args),
    /// Debug a state machine like gdb: commands on stdin (`help` lists them), events on stdout. `--input`
    /// values go to every command that starts a run.
    Debug(commands::debug::Args),
    /// List the records of an execution history file (`rafcon run` writes one). Exit 0 = listed, 2 = not
    /// a readable history.
    History(commands::history::Args),
    /// Serve the GUI and the remote protocol (docs/protocol.md) for the given machines.
    Serve(commands::serve::Args),
    #[cfg(feature = "fleet")]
    /// A ground station for a fleet of robots over Zenoh: keeps every robot's events, serves the fleet
    /// page and `/api/fleet` (docs/fleet.md).
    Station(commands::station::Args),
    /// Benchmark runner: time loading, saving and running one workload of ../shared/bench and print
    /// one JSON line (see bench/README.md).
    Bench(commands::bench::Args),
    /// Say which Python scripts run with: the interpreter, the virtual environment, the site-packages,
    /// whether RAFCON itself is installed there. Exit 0 = fine, 1 = a problem (explained).
    Doctor(commands::doctor::Args),
}

/// No transparent huge pages for this process. mimalloc asks for them on its arena, and the kernel then
/// zeroes (or first compacts) 2 MiB at the first touch of each: runs stalled for milliseconds at random
/// points (chain-1000 took 3 or 10 ms, preempt-100's latency reached 9 ms, barrier-500 90 ms) and peak
/// memory grew (barrier-500 130 MiB instead of 40, big-20000 111 instead of 83). See docs/benchmarks.md.
fn no_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: a process-wide flag read by the kernel at page faults; no memory is passed.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

/// Runs the command `args` names (`args[0]` is the program name) and returns its exit status. Usage errors
/// print clap's message and return 2 (`--help` and its like 0) rather than exiting the process.
pub fn main<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    no_huge_pages();
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    if cli.version {
        return commands::doctor::version();
    }
    let Some(command) = cli.command else {
        use clap::CommandFactory;
        let _ = Cli::command().print_help();
        return 2;
    };
    match command {
        Command::Validate(a) => commands::validate::run(a),
        Command::Tree(a) => commands::tree::run(a),
        Command::Save(a) => commands::save::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Serve(a) => commands::serve::run(a),
        #[cfg(feature = "fleet")]
        Command::Station(a) => commands::station::run(a),
        Command::Debug(a) => commands::debug::run(a),
        Command::History(a) => commands::history::run(a),
        Command::Doctor(a) => commands::doctor::run(a),
    }
}
