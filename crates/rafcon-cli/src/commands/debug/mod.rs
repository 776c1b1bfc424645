//! `rafcon debug DIR`: a terminal debugger for state machines, like gdb. Commands come line by line on
//! stdin (a terminal or a pipe, so sessions can be scripted); execution events and the result of every
//! command go to stdout as readable lines, or with `--json` as one JSON object per line: the events as the
//! protocol's `Event`s (docs/protocol.md), the results and errors as `{"type": "result" | "error", …}`.
//!
//! Three threads take part: the main thread reads and runs commands, the printer thread turns engine
//! events into lines (and remembers what `inputs` and `wait` need), and the engine runs the machine. The
//! engine never waits for either of them (its lossless event channel is read at the printer's pace).
//!
//! By concern: [`grammar`] (command lines), [`lookup`] (state paths and names), [`print`] (lines),
//! [`dispatch`] (what the commands do).

mod dispatch;
mod grammar;
mod lookup;
mod print;

use super::run::EXIT_INVALID;
use crate::execution::{LogPrinter, RunArgs};
use crate::machine_args::Runnable;
use crate::output;
use dispatch::{Session, alive};
use grammar::{Command, first_word, parse_command};
use lookup::StateIndex;
use print::{Out, Printer, Tracker};
use rafcon_engine::Engine;
use serde_json::Map;
use std::io::{BufRead, IsTerminal};
use std::sync::Arc;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Print one JSON object per line on stdout for every event and every command's result.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> u8 {
    let Runnable { setup, mut loaded, machine } = match args.run.load("rafcon debug") {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return EXIT_INVALID;
        }
    };
    let index = Arc::new(StateIndex::new(&machine));
    let config = args.run.engine_config(&setup.config);
    let grace = config.escalation_grace;
    let folders = std::mem::take(&mut loaded.folders);
    let engine = match args.run.engine(machine, folders, config, setup.loader) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("rafcon debug: {e}");
            return EXIT_INVALID;
        }
    };
    let out = Out { json: args.json };
    let tracker = Arc::new(Tracker::default());
    // Paced: a script printing faster than the lines are written waits for them (none is lost).
    let printer =
        Printer::start(engine.subscribe_paced(), out, index.clone(), tracker.clone(), Arc::downgrade(&engine));
    // Text mode shows log lines as `rafcon run` does (stderr, RAFCON's format); JSON mode as `log` events.
    let logs = (!args.json).then(|| LogPrinter::start(&engine, args.run.log_level));
    install_ctrl_c(&engine, &tracker, grace);

    let mut session = Session { engine, index, out, tracker, mark: None, inputs: args.run.inputs, grace };
    let prompt = !args.json && std::io::stdin().is_terminal();
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut line = Vec::new();
    loop {
        if prompt {
            output::print("(rafcon) ");
        }
        line.clear();
        match input.read_until(b'\n', &mut line) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e) => {
                out.error("input", &format!("cannot read stdin: {e}"));
                break;
            }
        }
        let text = String::from_utf8_lossy(&line);
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        match parse_command(text) {
            Ok(Command::Quit) => break,
            Ok(cmd) => session.execute(cmd),
            Err(e) => out.error(first_word(text), &e.to_string()),
        }
    }
    session.quit();
    printer.finish();
    if let Some(l) = logs {
        l.finish();
    }
    out.result("quit", Map::new(), "bye");
    0
}

/// Ctrl-C pauses a machine that runs freely (and ends a `wait`); otherwise it stops the machine and leaves.
fn install_ctrl_c(engine: &Arc<Engine>, tracker: &Arc<Tracker>, grace: Duration) {
    let engine = Arc::downgrade(engine);
    let tracker = tracker.clone();
    let installed = ctrlc::set_handler(move || {
        if let Some(e) = engine.upgrade() {
            if alive(&e) && e.holds().is_empty() {
                eprintln!("rafcon debug: interrupted; pausing (Ctrl-C again while it holds to leave)");
                let _ = e.pause();
                tracker.update(|s| s.interrupts += 1);
                return;
            }
            if alive(&e) {
                let _ = e.stop();
                let _ = e.join(Some(grace + Duration::from_secs(2)));
            }
        }
        std::process::exit(130);
    });
    if let Err(e) = installed {
        eprintln!("rafcon debug: cannot handle Ctrl-C: {e}");
    }
}
