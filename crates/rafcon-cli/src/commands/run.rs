//! `rafcon run DIR`: loads, validates and runs a machine to its end, like RAFCON's `rafcon_core -o DIR`.
//! Logs go to stderr; `--json` prints one result object on stdout. Ctrl-C stops the machine as RAFCON's
//! stop does (preemption handlers run); a second Ctrl-C exits at once.

use crate::execution::{LogPrinter, RunArgs, value_json};
use crate::machine_args::Runnable;
use rafcon_engine::{EngineConfig, StartOptions};
use rafcon_model::StateLookup;
use serde_json::{Value as J, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// Exit codes.
pub const EXIT_ABORTED: u8 = 1;
pub const EXIT_PREEMPTED: u8 = 2;
pub const EXIT_INVALID: u8 = 3;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Start at this state instead of the start state: a path of state ids or names (ROOT/A/B, A/B,
    /// root/Child A, a unique name alone).
    #[arg(long, value_name = "STATE_PATH")]
    pub start_from: Option<String>,
    /// Print one JSON object with outcome, outputs, global variables, states executed and time on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub history: crate::commands::history::RunHistoryArgs,
}

pub fn run(args: Args) -> u8 {
    let Runnable { setup, mut loaded, machine } = match args.run.load("rafcon run") {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return EXIT_INVALID;
        }
    };
    let start_from = match &args.start_from {
        None => None,
        Some(p) => match StateLookup::new(&machine).resolve(p) {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("rafcon run: --start-from: {e}");
                return EXIT_INVALID;
            }
        },
    };
    let (start_from, replay) = match args.history.replay() {
        Ok(Some((path, replay))) => (Some(path), Some(replay)),
        Ok(None) => (start_from, None),
        Err(e) => {
            eprintln!("rafcon run: {e}");
            return EXIT_INVALID;
        }
    };
    let writer = match args.history.writer_for_run(&setup.config, &args.run.dir, &machine.root.name) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("rafcon run: {e}");
            return EXIT_INVALID;
        }
    };
    let config = EngineConfig {
        record_consumer: writer.as_ref().map(|w| w.consumer()),
        ..args.run.engine_config(&setup.config)
    };
    let folders = std::mem::take(&mut loaded.folders);
    crate::release_freed_memory();
    let engine = match args.run.engine(machine, folders, config, setup.loader) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("rafcon run: {e}");
            return EXIT_INVALID;
        }
    };
    // Dialogs of the generic libraries: asked on the terminal if stdin is one, else closed unanswered.
    if let Some(dialogs) = crate::dialogs::TerminalDialogs::if_terminal() {
        engine.set_dialogs(Arc::new(dialogs));
    }
    let printer = LogPrinter::start(&engine, args.run.log_level);

    // First Ctrl-C (or SIGTERM): stop as RAFCON's stop does. Second: leave at once.
    let signals = Arc::new(AtomicU32::new(0));
    {
        let engine = Arc::downgrade(&engine);
        let signals = signals.clone();
        let installed = ctrlc::set_handler(move || {
            if signals.fetch_add(1, Ordering::SeqCst) == 0 {
                eprintln!("rafcon run: stopping the state machine (press Ctrl-C again to exit at once)");
                if let Some(e) = engine.upgrade() {
                    let _ = e.stop();
                }
            } else {
                eprintln!("rafcon run: exiting without waiting for the state machine");
                std::process::exit(EXIT_PREEMPTED as i32);
            }
        });
        if let Err(e) = installed {
            eprintln!("rafcon run: cannot handle Ctrl-C: {e}");
        }
    }

    let started = engine.start(StartOptions { start_from, inputs: args.run.inputs, replay, ..StartOptions::default() });
    if let Err(e) = started {
        printer.finish();
        eprintln!("rafcon run: {e}");
        return EXIT_INVALID;
    }
    let result = engine.join(None);
    printer.finish();
    if let Some(Err(e)) = writer.map(|w| w.finish()) {
        eprintln!("rafcon run: {e}");
    }
    let Some(result) = result else {
        eprintln!("rafcon run: the run ended without a result");
        return EXIT_ABORTED;
    };
    if args.json {
        let outputs: serde_json::Map<String, J> =
            result.outputs.iter().map(|(k, v)| (k.clone(), value_json(v))).collect();
        let gvars: serde_json::Map<String, J> =
            engine.gvm().snapshot().iter().map(|(k, v)| (k.clone(), value_json(v))).collect();
        let line = json!({
            "outcome": {"id": result.outcome.id.0, "name": result.outcome.name},
            "outputs": outputs,
            "global_variables": gvars,
            "states_executed": result.states_executed,
            "exec_s": result.exec_time.as_secs_f64(),
        });
        println!("{line}");
    } else {
        eprintln!(
            "rafcon run: finished on outcome {} ({}) after {} states in {:.3} s",
            result.outcome.name,
            result.outcome.id,
            result.states_executed,
            result.exec_time.as_secs_f64()
        );
    }
    match result.outcome.id.0 {
        id if id >= 0 => 0,
        -1 => EXIT_ABORTED,
        _ => EXIT_PREEMPTED,
    }
}
