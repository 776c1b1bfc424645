//! `rafcon run DIR`: loads, validates and runs a machine to its end, like RAFCON's `rafcon_core -o DIR`.
//! Logs go to stderr; `--json` prints one result object on stdout. Ctrl-C stops the machine as RAFCON's
//! stop does (preemption handlers run); a second Ctrl-C exits at once, `--json` still printing a result (outcome
//! preempted, the states left running).

use crate::execution::{LogPrinter, RunArgs, python_json};
use crate::machine_args::Runnable;
use rafcon_engine::{EngineConfig, StartOptions};
use rafcon_model::{StateLookup, Value};
use serde_json::{Value as J, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Instant;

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

    // First Ctrl-C (or SIGTERM): stop as RAFCON's stop does. Second: leave at once, with the result so far.
    let signals = Arc::new(AtomicU32::new(0));
    let reported = Arc::new(AtomicBool::new(false));
    let began = Instant::now();
    {
        let engine = Arc::downgrade(&engine);
        let (signals, reported, states) = (signals.clone(), reported.clone(), printer.states_entered());
        let json = args.json;
        let installed = ctrlc::set_handler(move || {
            if signals.fetch_add(1, Ordering::SeqCst) == 0 {
                eprintln!("rafcon run: stopping the state machine (press Ctrl-C again to exit at once)");
                if let Some(e) = engine.upgrade() {
                    let _ = e.stop();
                }
                return;
            }
            let left: Vec<String> = engine
                .upgrade()
                .map(|e| e.active_states().iter().map(|a| a.path.to_string()).collect())
                .unwrap_or_default();
            eprintln!(
                "rafcon run: exiting without waiting for the state machine ({} state(s) still running: {})",
                left.len(),
                left.join(", ")
            );
            if json && !reported.swap(true, Ordering::SeqCst) {
                let gvars = engine.upgrade().map(|e| e.gvm().snapshot()).unwrap_or_default();
                let mut line = result_json(
                    (-2, "preempted"),
                    &[],
                    &gvars,
                    states.load(Ordering::SeqCst),
                    began.elapsed().as_secs_f64(),
                );
                line["left_running"] = json!(left);
                let _ = crate::output::try_print(&format!("{line}\n"));
            }
            std::process::exit(EXIT_PREEMPTED as i32);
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
    if args.json && !reported.swap(true, Ordering::SeqCst) {
        let line = result_json(
            (result.outcome.id.0, &result.outcome.name),
            &result.outputs,
            &engine.gvm().snapshot(),
            result.states_executed,
            result.exec_time.as_secs_f64(),
        );
        // A reader that went away (`rafcon run --json | head -c 10`) changes nothing of the run's status.
        let _ = crate::output::try_print(&format!("{line}\n"));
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

/// The object `--json` prints: outcome, the root's outputs, the global variables, states run and time.
fn result_json(
    outcome: (i64, &str),
    outputs: &[(String, Value)],
    gvars: &[(String, Value)],
    states_executed: u64,
    exec_s: f64,
) -> J {
    let named = |values: &[(String, Value)]| -> serde_json::Map<String, J> {
        values.iter().map(|(k, v)| (k.clone(), python_json(v))).collect()
    };
    json!({
        "outcome": {"id": outcome.0, "name": outcome.1},
        "outputs": named(outputs),
        "global_variables": named(gvars),
        "states_executed": states_executed,
        "exec_s": exec_s,
    })
}
