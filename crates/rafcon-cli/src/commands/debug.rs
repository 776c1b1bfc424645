//! `rafcon debug DIR`: a terminal debugger for state machines, like gdb. Commands come line by line on
//! stdin (a terminal or a pipe, so sessions can be scripted); execution events and the result of every
//! command go to stdout as readable lines, or with `--json` as one JSON object per line.
//!
//! Three threads take part: the main thread reads and runs commands, the printer thread turns engine
//! events into lines (and remembers what `inputs` and `wait` need), and the engine runs the machine. The
//! engine never waits for either of them (its lossless event channel is read at the printer's pace).

use crate::execution::{LogPrinter, RunArgs, value_json};
use crate::machine_args::Runnable;
use crate::output;
use rafcon_engine::{
    ControlError, Engine, EngineMode, Event, EventKind, PacedReceiver, RecordKind, RunId, StartMode, StartOptions, Step,
};
use rafcon_model::{LookupError, Outcome, StateLookup, StateMachine, StatePath, Value};
use serde_json::{Map, Value as J, json};
use std::collections::HashMap;
use std::io::{BufRead, IsTerminal};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::run::EXIT_INVALID;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Print one JSON object per line on stdout for every event and every command's result.
    #[arg(long)]
    pub json: bool,
}

const HELP: &str = "\
Commands (PATH: state ids from the root `ROOT/A/B`, ids below the root `A/B`, or state names `Counter/Check`;
a library's content may be left out of a path of names; a single name is looked up anywhere when unique):
  start                 start the machine (with the --input values); while it holds: continue
  pause                 hold at the next decision point
  continue (c)          run on freely
  stop                  stop the run (preemption handlers run)
  step (s)              step into: run exactly one more state; entering a container is the step
  next (n)              step over: run the next state of the holding container whole
  finish                step out: run until the parent of the holding container holds
  back                  step backwards
  run-to PATH           run until execution is about to start PATH, and hold before it
  run-only PATH         run just the state PATH, then stop
  run-selected PATH     run the state PATH, then hold before its next sibling
  start-from PATH       start at PATH instead of the start state (custom entry point)
  start-from-history FILE:ITEM
                        hold before the state of record ITEM of history FILE (`rafcon history` lists them)
                        with the data it had then; `continue` runs on from there
  break (b) PATH        breakpoint before PATH (in a library: in every use of it)
  delete PATH           remove its breakpoint (`delete` alone: every breakpoint)
  disable PATH / enable PATH
  status                mode, where execution holds, active states, breakpoints
  inputs PATH           the inputs of PATH's running or last activation
  history               the execution history of the run (records taken back by backward steps left out)
  gvm [NAME [= JSON]]   list, get or set global variables
  wait [SECONDS]        block until execution comes to rest (every concurrent branch holds, waits without
                        a time limit or has ended) or the run ends, at most SECONDS; says where it holds
  help, quit (q)        quit (also end of input) stops a running machine
Steps, `start`, `run-to` and the like return at once: a script waits for their effect with `wait`.";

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
    let printer = Printer::start(engine.subscribe_paced(), out, index.clone(), tracker.clone());
    // Text mode shows log lines as `rafcon run` does (stderr, RAFCON's format); JSON mode as events.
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

// ---------------------------------------------------------------------------------------------------------
// Commands

/// One command line, parsed.
#[derive(Clone, Debug, PartialEq)]
enum Command {
    Start,
    Pause,
    Continue,
    Stop,
    Step,
    Next,
    Finish,
    Back,
    RunTo(String),
    RunOnly(String),
    RunSelected(String),
    StartFrom(String),
    StartFromHistory(String),
    Break(String),
    Delete(Option<String>),
    Enable(String, bool),
    Status,
    Inputs(String),
    History,
    Gvm(Option<(String, Option<String>)>),
    Wait(Option<Duration>),
    Help,
    Quit,
}

impl Command {
    /// The name results and errors are reported under.
    fn name(&self) -> &'static str {
        match self {
            Command::Start => "start",
            Command::Pause => "pause",
            Command::Continue => "continue",
            Command::Stop => "stop",
            Command::Step => "step",
            Command::Next => "next",
            Command::Finish => "finish",
            Command::Back => "back",
            Command::RunTo(_) => "run-to",
            Command::RunOnly(_) => "run-only",
            Command::RunSelected(_) => "run-selected",
            Command::StartFrom(_) => "start-from",
            Command::StartFromHistory(_) => "start-from-history",
            Command::Break(_) => "break",
            Command::Delete(_) => "delete",
            Command::Enable(_, true) => "enable",
            Command::Enable(_, false) => "disable",
            Command::Status => "status",
            Command::Inputs(_) => "inputs",
            Command::History => "history",
            Command::Gvm(_) => "gvm",
            Command::Wait(_) => "wait",
            Command::Help => "help",
            Command::Quit => "quit",
        }
    }
}

fn first_word(text: &str) -> &str {
    text.split_whitespace().next().unwrap_or("")
}

/// Why a command failed; the session goes on.
#[derive(Debug)]
enum CommandError {
    Unknown(String),
    Usage(&'static str),
    BadArgument(String),
    Path(LookupError),
    Control(ControlError),
    /// A step was asked for while execution does not hold.
    NotHolding(EngineMode),
    NotRunYet(String),
    BadJson(String),
    NoVariable(String),
    NothingToWaitFor,
    Timeout(Duration),
    Interrupted,
}

impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CommandError::Unknown(c) => write!(f, "unknown command {c:?}; `help` lists the commands"),
            CommandError::Usage(u) => write!(f, "usage: {u}"),
            CommandError::BadArgument(m) => f.write_str(m),
            CommandError::Path(e) => write!(f, "{e}"),
            CommandError::Control(e) => write!(f, "{e}"),
            CommandError::NotHolding(mode) => write!(
                f,
                "execution does not hold anywhere (mode {}); `pause` first, or `wait` until it holds",
                mode.name()
            ),
            CommandError::NotRunYet(s) => write!(f, "{s} has not run yet in this session"),
            CommandError::BadJson(e) => write!(f, "not a JSON value: {e}"),
            CommandError::NoVariable(n) => write!(f, "there is no global variable {n:?}"),
            CommandError::NothingToWaitFor => f.write_str("nothing to wait for: start the machine first"),
            CommandError::Timeout(d) => {
                write!(f, "execution neither held nor ended within {} s", d.as_secs_f64())
            }
            CommandError::Interrupted => f.write_str("interrupted"),
        }
    }
}

impl From<ControlError> for CommandError {
    fn from(e: ControlError) -> Self {
        CommandError::Control(e)
    }
}

fn parse_command(line: &str) -> Result<Command, CommandError> {
    let (word, rest) = match line.split_once(char::is_whitespace) {
        Some((w, r)) => (w, r.trim()),
        None => (line, ""),
    };
    let path = |usage: &'static str| {
        if rest.is_empty() { Err(CommandError::Usage(usage)) } else { Ok(rest.to_string()) }
    };
    let none = |c: Command| {
        if rest.is_empty() { Ok(c) } else { Err(CommandError::BadArgument(format!("`{word}` takes no argument"))) }
    };
    match word {
        "start" | "run" => none(Command::Start),
        "pause" => none(Command::Pause),
        "continue" | "c" | "resume" => none(Command::Continue),
        "stop" => none(Command::Stop),
        "step" | "s" => none(Command::Step),
        "next" | "n" => none(Command::Next),
        "finish" | "out" => none(Command::Finish),
        "back" => none(Command::Back),
        "run-to" => Ok(Command::RunTo(path("run-to PATH")?)),
        "run-only" => Ok(Command::RunOnly(path("run-only PATH")?)),
        "run-selected" => Ok(Command::RunSelected(path("run-selected PATH")?)),
        "start-from" => Ok(Command::StartFrom(path("start-from PATH")?)),
        "start-from-history" => Ok(Command::StartFromHistory(path("start-from-history FILE:ITEM")?)),
        "break" | "b" => Ok(Command::Break(path("break PATH")?)),
        "delete" => Ok(Command::Delete((!rest.is_empty()).then(|| rest.to_string()))),
        "enable" => Ok(Command::Enable(path("enable PATH")?, true)),
        "disable" => Ok(Command::Enable(path("disable PATH")?, false)),
        "status" | "info" => none(Command::Status),
        "inputs" => Ok(Command::Inputs(path("inputs PATH")?)),
        "history" => none(Command::History),
        "gvm" => parse_gvm(rest),
        "wait" => parse_wait(rest),
        "help" | "h" | "?" => Ok(Command::Help),
        "quit" | "q" | "exit" => none(Command::Quit),
        other => Err(CommandError::Unknown(other.to_string())),
    }
}

fn parse_gvm(rest: &str) -> Result<Command, CommandError> {
    if rest.is_empty() {
        return Ok(Command::Gvm(None));
    }
    let (name, value) = match rest.split_once('=') {
        Some((n, v)) => (n.trim(), Some(v.trim().to_string())),
        None => (rest, None),
    };
    if name.is_empty() || name.contains(char::is_whitespace) {
        return Err(CommandError::Usage("gvm [NAME [= JSON]]"));
    }
    Ok(Command::Gvm(Some((name.to_string(), value))))
}

fn parse_wait(rest: &str) -> Result<Command, CommandError> {
    if rest.is_empty() {
        return Ok(Command::Wait(None));
    }
    rest.parse::<f64>()
        .ok()
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .map(|d| Command::Wait(Some(d)))
        .ok_or_else(|| CommandError::BadArgument(format!("wait: {rest:?} is not a number of seconds")))
}

/// Parses a global variable's new value: strict JSON, unlike `--gvm`, so that a typo is an error.
fn parse_json_value(text: &str) -> Result<Value, CommandError> {
    let j: J = serde_json::from_str(text).map_err(|e| CommandError::BadJson(format!("{text}: {e}")))?;
    serde_json::from_value::<Value>(j).map_err(|e| CommandError::BadJson(e.to_string()))
}

// ---------------------------------------------------------------------------------------------------------
// State paths

/// Every state of the machine (library contents included) with its path of names, for resolving the
/// PATH arguments and naming states in the output.
struct StateIndex {
    /// Path → (name, names joined by `/`).
    names: HashMap<StatePath, (String, String)>,
    lookup: StateLookup,
}

impl StateIndex {
    fn new(sm: &StateMachine) -> StateIndex {
        let lookup = StateLookup::new(sm);
        let names = lookup.states().map(|(p, name, joined)| (p.clone(), (name.to_string(), joined))).collect();
        StateIndex { names, lookup }
    }

    fn name(&self, path: &StatePath) -> &str {
        self.names.get(path).map_or("?", |(n, _)| n.as_str())
    }

    fn names(&self, path: &StatePath) -> &str {
        self.names.get(path).map_or("?", |(_, n)| n.as_str())
    }

    /// `Check [ROOT/A/CHECK]`.
    fn label(&self, path: &StatePath) -> String {
        format!("{} [{path}]", self.name(path))
    }

    /// Resolves a PATH argument as every command does ([`StateLookup`]).
    fn resolve(&self, text: &str) -> Result<StatePath, CommandError> {
        self.lookup.resolve(text).map_err(CommandError::Path)
    }
}

// ---------------------------------------------------------------------------------------------------------
// Output

/// Where lines go: stdout, readable or JSON. Each line is written whole (the printer thread and the
/// command loop both write).
#[derive(Clone, Copy)]
struct Out {
    json: bool,
}

impl Out {
    fn line(&self, j: J, text: &str) {
        if self.json {
            output::println(&j.to_string());
        } else {
            output::println(text);
        }
    }

    fn result(&self, command: &str, fields: Map<String, J>, text: &str) {
        let mut j = Map::new();
        j.insert("type".into(), json!("result"));
        j.insert("command".into(), json!(command));
        j.insert("ok".into(), json!(true));
        j.extend(fields);
        self.line(J::Object(j), text);
    }

    fn error(&self, command: &str, message: &str) {
        self.line(json!({"type": "error", "command": command, "message": message}), &format!("error: {message}"));
    }
}

fn values_json(values: &[(String, Value)]) -> J {
    J::Object(values.iter().map(|(k, v)| (k.clone(), value_json(v))).collect())
}

/// `{n: 3, limit: 5}`, values as Python's repr.
fn values_text(values: &[(String, Value)]) -> String {
    let inner: Vec<String> = values.iter().map(|(k, v)| format!("{k}: {}", v.repr())).collect();
    format!("{{{}}}", inner.join(", "))
}

fn outcome_json(o: &Outcome) -> J {
    json!({"id": o.id.0, "name": o.name})
}

fn mode_json(mode: EngineMode) -> J {
    json!({"mode": mode.name(), "mode_number": mode.number()})
}

// ---------------------------------------------------------------------------------------------------------
// Events

/// Where execution last came to a standstill.
#[derive(Clone, Debug)]
enum Stop {
    Held { path: Arc<StatePath>, breakpoint: bool },
    Finished { run: Option<RunId>, outcome: Outcome, states_executed: u64 },
}

#[derive(Default)]
struct Seen {
    /// The inputs of every state's last activation, and whether it is still running.
    inputs: HashMap<StatePath, (Vec<(String, Value)>, bool)>,
    /// The inputs of states held at a breakpoint, which they will start with.
    upcoming: HashMap<StatePath, Vec<(String, Value)>>,
    /// The last hold or end of a run, with its event number.
    stop: Option<(u64, Stop)>,
    /// The number of the next event to print: everything before it has been printed.
    printed: u64,
    /// Counts Ctrl-Cs: a `wait` ends on one.
    interrupts: u64,
    /// The printer has ended.
    closed: bool,
}

/// What the printer saw, shared with the command loop.
#[derive(Default)]
struct Tracker {
    seen: Mutex<Seen>,
    changed: Condvar,
}

impl Tracker {
    fn lock(&self) -> MutexGuard<'_, Seen> {
        self.seen.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn update(&self, f: impl FnOnce(&mut Seen)) {
        f(&mut self.lock());
        self.changed.notify_all();
    }
}

/// The thread that prints engine events.
struct Printer {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Printer {
    fn start(events: PacedReceiver<Event>, out: Out, index: Arc<StateIndex>, tracker: Arc<Tracker>) -> Printer {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let t = tracker.clone();
        let thread = std::thread::Builder::new()
            .name("rafcon-debug-events".into())
            .spawn(move || {
                loop {
                    let stopping = s.load(Ordering::SeqCst);
                    match events.recv_timeout(Duration::from_millis(20)) {
                        Ok(ev) => {
                            print_event(&ev, out, &index, &t);
                            t.update(|s| s.printed = s.printed.max(ev.seq + 1));
                        }
                        Err(RecvTimeoutError::Timeout) if !stopping => {}
                        Err(_) => break,
                    }
                }
                t.update(|s| s.closed = true);
            })
            .ok();
        if thread.is_none() {
            out.error("debug", "cannot start the thread that prints events");
            tracker.update(|s| s.closed = true);
        }
        Printer { stop, thread }
    }

    /// Prints what is left and ends the thread.
    fn finish(mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn print_event(ev: &Event, out: Out, index: &StateIndex, tracker: &Tracker) {
    let run = ev.run.map(|r| r.0);
    match &ev.kind {
        EventKind::ModeChanged { mode } => {
            out.line(
                json!({"type": "mode", "mode": mode.name(), "mode_number": mode.number()}),
                &format!("◆ mode {}", mode.name()),
            );
        }
        EventKind::RunStarted { root, start_from } => {
            let from = start_from.as_ref().map(|p| p.to_string());
            let text = match start_from {
                Some(p) => format!("▶ run {} started at {}", run.unwrap_or(0), index.label(p)),
                None => format!("▶ run {} started: {}", run.unwrap_or(0), index.label(root)),
            };
            out.line(json!({"type": "run_started", "run": run, "root": root.to_string(), "start_from": from}), &text);
        }
        EventKind::RunFinished { outcome, states_executed, exec_s } => {
            out.line(
                json!({"type": "run_finished", "run": run, "outcome": outcome_json(outcome),
                    "states_executed": states_executed, "exec_s": exec_s}),
                &format!(
                    "● run {} finished on outcome {} ({}) after {states_executed} states in {exec_s:.3} s",
                    run.unwrap_or(0),
                    outcome.name,
                    outcome.id
                ),
            );
            tracker.update(|s| {
                s.stop = Some((
                    ev.seq,
                    Stop::Finished { run: ev.run, outcome: outcome.clone(), states_executed: *states_executed },
                ));
            });
        }
        EventKind::StateEntered { activation, path, state, .. } => {
            let inputs = ev.kind.named_values();
            let text = if inputs.is_empty() {
                format!("→ entered {}", index.label(path))
            } else {
                format!("→ entered {} inputs {}", index.label(path), values_text(&inputs))
            };
            out.line(
                json!({"type": "entered", "run": run, "activation": activation, "path": path.to_string(),
                    "names": index.names(path), "name": state.name, "state_type": state.state_type().class_name(),
                    "inputs": values_json(&inputs)}),
                &text,
            );
            tracker.update(|s| {
                s.upcoming.remove(&**path);
                s.inputs.insert((**path).clone(), (inputs, true));
            });
        }
        EventKind::StateLeft { activation, path, state, outcome, .. } => {
            let outputs = ev.kind.named_values();
            let mut text = format!("← left {}: outcome {}", state.name, outcome.name);
            if !outputs.is_empty() {
                text.push_str(&format!(" outputs {}", values_text(&outputs)));
            }
            out.line(
                json!({"type": "left", "run": run, "activation": activation, "path": path.to_string(),
                    "names": index.names(path), "name": state.name, "state_type": state.state_type().class_name(),
                    "outcome": outcome_json(outcome), "outputs": values_json(&outputs)}),
                &text,
            );
            tracker.update(|s| {
                if let Some(entry) = s.inputs.get_mut(&**path) {
                    entry.1 = false;
                }
            });
        }
        EventKind::Held { path, breakpoint, inputs, .. } => {
            let why = if *breakpoint { " (breakpoint)" } else { "" };
            // At a breakpoint the held state's inputs are known already.
            let starting = inputs.as_ref().map(|_| ev.kind.named_values());
            let mut line = json!({"type": "held", "run": run, "path": path.to_string(), "names": index.names(path),
                "name": index.name(path), "breakpoint": breakpoint});
            let mut text = format!("■ holding before {}{why}", index.label(path));
            if let Some(values) = &starting {
                line["inputs"] = values_json(values);
                if !values.is_empty() {
                    text.push_str(&format!(" inputs {}", values_text(values)));
                }
            }
            out.line(line, &text);
            tracker.update(|s| {
                s.stop = Some((ev.seq, Stop::Held { path: path.clone(), breakpoint: *breakpoint }));
                if let Some(values) = starting {
                    s.upcoming.insert((**path).clone(), values);
                }
            });
        }
        EventKind::SteppedBack { path, state } => {
            out.line(
                json!({"type": "stepped_back", "run": run, "path": path.to_string(), "names": index.names(path),
                    "name": state.name}),
                &format!("↶ stepped back {}", index.label(path)),
            );
        }
        // In text mode the LogPrinter shows these on stderr.
        EventKind::Log { path, level, logger, message } if out.json => {
            out.line(
                json!({"type": "log", "run": run, "level": level.name(), "logger": logger, "message": message,
                    "path": path.as_ref().map(|p| p.to_string())}),
                "",
            );
        }
        EventKind::Escalated { path, after_s, attempt } if out.json => {
            out.line(
                json!({"type": "escalated", "run": run, "path": path.to_string(), "after_s": after_s,
                    "attempt": attempt}),
                "",
            );
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------------------------
// The session

struct Session {
    engine: Arc<Engine>,
    index: Arc<StateIndex>,
    out: Out,
    tracker: Arc<Tracker>,
    /// The event number just before the last command that let execution go on: `wait` waits for a hold or
    /// the end of a run from there on.
    mark: Option<u64>,
    inputs: Vec<(String, Value)>,
    grace: Duration,
}

/// Whether a run is alive (started and not yet finished or stopped). The engine announces a run's end
/// before its mode becomes `FINISHED`; a run whose result is there counts as ended.
fn alive(engine: &Engine) -> bool {
    !matches!(engine.mode(), EngineMode::Stopped | EngineMode::Finished) && engine.join(Some(Duration::ZERO)).is_none()
}

impl Session {
    fn execute(&mut self, cmd: Command) {
        let name = cmd.name();
        match self.run_command(cmd) {
            Ok((fields, text)) => self.out.result(name, fields, &text),
            Err(e) => self.out.error(name, &e.to_string()),
        }
    }

    /// Runs a control command that lets execution go on; `wait` then waits for its effect.
    fn release<T>(&mut self, f: impl FnOnce(&Engine) -> Result<T, ControlError>) -> Result<T, CommandError> {
        let mark = self.engine.events().next_seq();
        let r = f(&self.engine)?;
        self.mark = Some(mark);
        Ok(r)
    }

    /// Execution holds, and has not been let go since.
    fn holding(&self) -> bool {
        if self.engine.holds().is_empty() {
            return false;
        }
        let seen = self.tracker.lock();
        matches!(&seen.stop, Some((seq, Stop::Held { .. })) if self.mark.is_none_or(|m| *seq >= m))
    }

    /// Steps need a hold (or a stopped machine, which they start in step mode).
    fn check_step(&self) -> Result<(), CommandError> {
        if alive(&self.engine) && !self.holding() {
            return Err(CommandError::NotHolding(self.engine.mode()));
        }
        Ok(())
    }

    fn started(&self, run: Option<RunId>, what: &str) -> (Map<String, J>, String) {
        let mut fields = Map::new();
        if let Some(r) = run {
            fields.insert("run".into(), json!(r.0));
        }
        let text = match run {
            Some(r) => format!("{what} ({r})"),
            None => what.to_string(),
        };
        (fields, text)
    }

    fn run_command(&mut self, cmd: Command) -> Result<(Map<String, J>, String), CommandError> {
        let engine = self.engine.clone();
        match cmd {
            Command::Start => {
                if alive(&engine) {
                    // RAFCON's start on a running machine resumes it.
                    self.release(|e| e.resume())?;
                    let (mut f, t) = self.started(None, "resumed");
                    f.insert("resumed".into(), json!(true));
                    return Ok((f, t));
                }
                let opts = StartOptions { inputs: self.inputs.clone(), ..StartOptions::default() };
                let run = self.release(|e| e.start(opts))?;
                Ok(self.started(Some(run), "started"))
            }
            Command::Pause => {
                engine.pause()?;
                Ok((Map::new(), "pausing".into()))
            }
            Command::Continue => {
                self.release(|e| e.resume())?;
                Ok((Map::new(), "continuing".into()))
            }
            Command::Stop => {
                self.release(|e| e.stop())?;
                Ok((Map::new(), "stopping".into()))
            }
            Command::Step | Command::Next | Command::Finish if !alive(&engine) => {
                // A stopped machine starts (with the session's inputs) and holds before its first state, in
                // the step's mode, as RAFCON's step commands do.
                let step = match cmd {
                    Command::Next => Step::Over,
                    Command::Finish => Step::Out,
                    _ => Step::Into,
                };
                let opts = StartOptions {
                    inputs: self.inputs.clone(),
                    mode: StartMode::Stepping(step),
                    ..StartOptions::default()
                };
                let run = self.release(|e| e.start(opts))?;
                Ok(self.started(Some(run), "started, holding before the first state"))
            }
            Command::Step => {
                self.check_step()?;
                let run = self.release(|e| e.step_into())?;
                Ok(self.started(run, "stepping into"))
            }
            Command::Next => {
                self.check_step()?;
                let run = self.release(|e| e.step_over())?;
                Ok(self.started(run, "stepping over"))
            }
            Command::Finish => {
                self.check_step()?;
                let run = self.release(|e| e.step_out())?;
                Ok(self.started(run, "stepping out"))
            }
            Command::Back => {
                self.check_step()?;
                self.release(|e| e.step_back())?;
                Ok((Map::new(), "stepping back".into()))
            }
            Command::RunTo(p) => {
                let path = self.index.resolve(&p)?;
                let run = if alive(&engine) {
                    self.release(|e| e.run_to(path.clone()))?
                } else {
                    let opts = StartOptions {
                        inputs: self.inputs.clone(),
                        mode: StartMode::RunTo(path.clone()),
                        ..StartOptions::default()
                    };
                    Some(self.release(|e| e.start(opts))?)
                };
                let (mut f, t) = self.started(run, &format!("running to {}", self.index.label(&path)));
                f.insert("path".into(), json!(path.to_string()));
                Ok((f, t))
            }
            Command::RunOnly(p) => self.run_selected(&p, true),
            Command::RunSelected(p) => self.run_selected(&p, false),
            Command::StartFrom(p) => {
                let path = self.index.resolve(&p)?;
                let opts = StartOptions {
                    start_from: Some(path.clone()),
                    inputs: self.inputs.clone(),
                    ..StartOptions::default()
                };
                let run = self.release(|e| e.start(opts))?;
                let (mut f, t) = self.started(Some(run), &format!("started at {}", self.index.label(&path)));
                f.insert("path".into(), json!(path.to_string()));
                Ok((f, t))
            }
            Command::StartFromHistory(arg) => {
                if alive(&engine) {
                    return Err(ControlError::NotStopped("start-from-history").into());
                }
                let (path, replay) = super::history::history_point(&arg).map_err(CommandError::BadArgument)?;
                let opts = StartOptions {
                    start_from: Some(path.clone()),
                    inputs: self.inputs.clone(),
                    replay: Some(rafcon_engine::Replay { hold: true, ..replay }),
                    ..StartOptions::default()
                };
                let run = self.release(|e| e.start(opts))?;
                let what = format!("started from the history, holding before {}", self.index.label(&path));
                let (mut f, t) = self.started(Some(run), &what);
                f.insert("path".into(), json!(path.to_string()));
                Ok((f, t))
            }
            Command::Break(p) => {
                let path = self.index.resolve(&p)?;
                let bp = engine.add_breakpoint(&path)?;
                let paths: Vec<String> = engine.breakpoint_paths(&bp.key).iter().map(|p| p.to_string()).collect();
                let mut text = format!("breakpoint on {} (key {})", self.index.label(&path), bp.key);
                if paths.len() > 1 {
                    text.push_str(&format!(", also fires at {}", paths.join(", ")));
                }
                let mut f = Map::new();
                f.insert("path".into(), json!(path.to_string()));
                f.insert("key".into(), json!(bp.key));
                f.insert("paths".into(), json!(paths));
                Ok((f, text))
            }
            Command::Delete(None) => {
                engine.clear_breakpoints();
                Ok((Map::new(), "deleted every breakpoint".into()))
            }
            Command::Delete(Some(p)) => {
                let path = self.index.resolve(&p)?;
                engine.remove_breakpoint(&path)?;
                let mut f = Map::new();
                f.insert("path".into(), json!(path.to_string()));
                Ok((f, format!("deleted the breakpoint on {}", self.index.label(&path))))
            }
            Command::Enable(p, on) => {
                let path = self.index.resolve(&p)?;
                engine.enable_breakpoint(&path, on)?;
                let mut f = Map::new();
                f.insert("path".into(), json!(path.to_string()));
                f.insert("enabled".into(), json!(on));
                let what = if on { "enabled" } else { "disabled" };
                Ok((f, format!("{what} the breakpoint on {}", self.index.label(&path))))
            }
            Command::Status => Ok(self.status()),
            Command::Inputs(p) => self.inputs(&p),
            Command::History => Ok(self.history()),
            Command::Gvm(arg) => self.gvm(arg),
            Command::Wait(timeout) => self.wait(timeout),
            Command::Help => {
                let mut f = Map::new();
                f.insert("help".into(), json!(HELP));
                Ok((f, HELP.to_string()))
            }
            Command::Quit => Ok((Map::new(), String::new())),
        }
    }

    fn run_selected(&mut self, p: &str, only: bool) -> Result<(Map<String, J>, String), CommandError> {
        let path = self.index.resolve(p)?;
        if alive(&self.engine) {
            return Err(ControlError::NotStopped(if only { "run only" } else { "run selected" }).into());
        }
        let opts = StartOptions {
            inputs: self.inputs.clone(),
            mode: StartMode::RunSelected { path: path.clone(), only },
            ..StartOptions::default()
        };
        let run = self.release(|e| e.start(opts))?;
        let what = if only { "running only" } else { "running" };
        let (mut f, t) = self.started(Some(run), &format!("{what} {}", self.index.label(&path)));
        f.insert("path".into(), json!(path.to_string()));
        Ok((f, t))
    }

    fn status(&self) -> (Map<String, J>, String) {
        let e = &self.engine;
        let mode = e.mode();
        let idx = &self.index;
        let holds = e.holds();
        let active = e.active_states();
        let breakpoints = e.breakpoints();
        let mut f = match mode_json(mode) {
            J::Object(m) => m,
            _ => Map::new(),
        };
        f.insert(
            "holding".into(),
            J::Array(
                holds
                    .iter()
                    .map(|h| json!({"path": h.before.to_string(), "names": idx.names(&h.before), "name": idx.name(&h.before), "breakpoint": h.breakpoint}))
                    .collect(),
            ),
        );
        f.insert(
            "active".into(),
            J::Array(
                active
                    .iter()
                    .map(|a| json!({"path": a.path.to_string(), "names": idx.names(&a.path), "name": a.name, "status": a.status.name()}))
                    .collect(),
            ),
        );
        let bps: Vec<(J, String)> = breakpoints
            .iter()
            .map(|b| {
                let paths: Vec<String> = e.breakpoint_paths(&b.key).iter().map(|p| p.to_string()).collect();
                let state = if b.enabled { "enabled" } else { "disabled" };
                let text = format!("  {} (key {}) {state} at {}", b.name, b.key, paths.join(", "));
                (json!({"key": b.key, "name": b.name, "enabled": b.enabled, "paths": paths}), text)
            })
            .collect();
        let mut text = vec![format!("mode {}", mode.name())];
        for h in &holds {
            let why = if h.breakpoint { " (breakpoint)" } else { "" };
            text.push(format!("holding before {}{why}", idx.label(&h.before)));
        }
        if !active.is_empty() {
            text.push("active states:".into());
            text.extend(active.iter().map(|a| format!("  {} [{}] {}", a.name, a.path, a.status.name())));
        }
        if !bps.is_empty() {
            text.push("breakpoints:".into());
            text.extend(bps.iter().map(|(_, t)| t.clone()));
        }
        f.insert("breakpoints".into(), J::Array(bps.into_iter().map(|(j, _)| j).collect()));
        (f, text.join("\n"))
    }

    fn inputs(&self, p: &str) -> Result<(Map<String, J>, String), CommandError> {
        let path = self.index.resolve(p)?;
        let label = self.index.label(&path);
        let held_before = self.engine.holds().iter().any(|h| *h.before == path);
        let (inputs, running, when) = {
            let seen = self.tracker.lock();
            match (seen.upcoming.get(&path).filter(|_| held_before), seen.inputs.get(&path)) {
                // Held at a breakpoint: the inputs it is about to start with.
                (Some(next), _) => (next.clone(), false, "about to start; held at its breakpoint"),
                (None, Some((inputs, true))) => (inputs.clone(), true, "running"),
                // At a hold before the state (not a breakpoint), its new inputs come with its start.
                (None, Some((inputs, false))) if held_before => {
                    (inputs.clone(), false, "last activation; execution holds before its next one")
                }
                (None, Some((inputs, false))) => (inputs.clone(), false, "last activation"),
                (None, None) => return Err(CommandError::NotRunYet(label)),
            }
        };
        let mut f = Map::new();
        f.insert("path".into(), json!(path.to_string()));
        f.insert("names".into(), json!(self.index.names(&path)));
        f.insert("running".into(), json!(running));
        f.insert("inputs".into(), values_json(&inputs));
        f.insert("held_before".into(), json!(held_before));
        Ok((f, format!("{label} ({when}) inputs {}", values_text(&inputs))))
    }

    fn gvm(&self, arg: Option<(String, Option<String>)>) -> Result<(Map<String, J>, String), CommandError> {
        let gvm = self.engine.gvm();
        let mut f = Map::new();
        match arg {
            None => {
                let all = gvm.snapshot();
                f.insert("global_variables".into(), values_json(&all));
                let text = if all.is_empty() {
                    "no global variables".to_string()
                } else {
                    all.iter().map(|(k, v)| format!("{k} = {}", v.repr())).collect::<Vec<_>>().join("\n")
                };
                Ok((f, text))
            }
            Some((name, None)) => {
                let v = gvm.get(&name).ok_or_else(|| CommandError::NoVariable(name.clone()))?;
                let text = format!("{name} = {}", v.repr());
                f.insert("name".into(), json!(name));
                f.insert("value".into(), value_json(&v));
                Ok((f, text))
            }
            Some((name, Some(text))) => {
                let v = parse_json_value(&text)?;
                gvm.set(&name, v.clone());
                let text = format!("{name} = {}", v.repr());
                f.insert("name".into(), json!(name));
                f.insert("value".into(), value_json(&v));
                Ok((f, text))
            }
        }
    }

    /// Blocks until execution comes to rest or the run ends, after the last command that let it go on. At
    /// rest: something holds, and every concurrent branch holds, waits without a time limit or has ended
    /// (with concurrent branches, the first hold is not the last); the events up to then are printed.
    fn wait(&self, timeout: Option<Duration>) -> Result<(Map<String, J>, String), CommandError> {
        let Some(mark) = self.mark else { return Err(CommandError::NothingToWaitFor) };
        let deadline = timeout.and_then(|t| Instant::now().checked_add(t));
        let mut seen = self.tracker.lock();
        let interrupts = seen.interrupts;
        let stop = loop {
            if let Some((seq, stop @ Stop::Finished { .. })) = &seen.stop
                && *seq >= mark
            {
                break stop.clone();
            }
            if seen.interrupts != interrupts {
                return Err(CommandError::Interrupted);
            }
            if seen.closed {
                return Err(CommandError::BadArgument("the event stream has ended".into()));
            }
            if self.engine.at_rest() && seen.printed >= self.engine.events().next_seq() {
                let holds = self.engine.holds();
                // The hold announced last, if it still holds; else any.
                let last = match &seen.stop {
                    Some((seq, Stop::Held { path, .. })) if *seq >= mark => holds.iter().find(|h| h.before == *path),
                    _ => None,
                };
                if let Some(h) = last.or(holds.first()) {
                    break Stop::Held { path: h.before.clone(), breakpoint: h.breakpoint };
                }
            }
            let mut tick = Duration::from_millis(5);
            if let Some(d) = deadline {
                let now = Instant::now();
                if now >= d {
                    return Err(CommandError::Timeout(timeout.unwrap_or_default()));
                }
                tick = tick.min(d - now);
            }
            seen = self.tracker.changed.wait_timeout(seen, tick).unwrap_or_else(PoisonError::into_inner).0;
        };
        drop(seen);
        if matches!(stop, Stop::Finished { .. }) {
            // The run's thread sets the mode `FINISHED` right after announcing the end.
            let _ = self.engine.join(Some(self.grace + Duration::from_secs(5)));
        }
        let mode = self.engine.mode();
        let mut f = match mode_json(mode) {
            J::Object(m) => m,
            _ => Map::new(),
        };
        let idx = &self.index;
        let text = match stop {
            Stop::Held { path, breakpoint } => {
                f.insert("stopped".into(), json!("held"));
                f.insert("path".into(), json!(path.to_string()));
                f.insert("names".into(), json!(idx.names(&path)));
                f.insert("name".into(), json!(idx.name(&path)));
                f.insert("breakpoint".into(), json!(breakpoint));
                let holds = self.engine.holds();
                f.insert(
                    "holding".into(),
                    J::Array(
                        holds
                            .iter()
                            .map(|h| {
                                json!({"path": h.before.to_string(), "name": idx.name(&h.before),
                        "breakpoint": h.breakpoint})
                            })
                            .collect(),
                    ),
                );
                let why = if breakpoint { ", breakpoint" } else { "" };
                let mut text = format!("holds before {} (mode {}{why})", idx.label(&path), mode.name());
                let others: Vec<String> =
                    holds.iter().filter(|h| h.before != path).map(|h| idx.label(&h.before)).collect();
                if !others.is_empty() {
                    text.push_str(&format!(", and before {}", others.join(", ")));
                }
                text
            }
            Stop::Finished { run, outcome, states_executed } => {
                f.insert("stopped".into(), json!("finished"));
                f.insert("run".into(), json!(run.map(|r| r.0)));
                f.insert("outcome".into(), outcome_json(&outcome));
                f.insert("states_executed".into(), json!(states_executed));
                format!("the run finished on outcome {} ({})", outcome.name, outcome.id)
            }
        };
        Ok((f, text))
    }

    /// The records of the current (or last) run's in-memory history that were not taken back.
    fn history(&self) -> (Map<String, J>, String) {
        let records: Vec<rafcon_engine::Record> =
            self.engine.history().map(|h| h.records()).unwrap_or_default().into_iter().filter(|r| !r.undone).collect();
        let mut lines = Vec::with_capacity(records.len());
        let mut out = Vec::with_capacity(records.len());
        for r in &records {
            let (kind, call_type) = match &r.kind {
                RecordKind::Start => ("StateMachineStart", ""),
                RecordKind::Call(c) => ("Call", c.name()),
                RecordKind::Return(c, _) => ("Return", c.name()),
                RecordKind::Concurrency(_) => ("Concurrency", ""),
            };
            let outcome = r.outcome().map(|o| match (o.name.is_empty(), o.id.0) {
                (false, _) => o.name,
                (true, -1) => "aborted".into(),
                (true, -2) => "preempted".into(),
                (true, id) => format!("outcome {id}"),
            });
            let ended = outcome.as_ref().map(|o| format!(": {o}")).unwrap_or_default();
            lines.push(format!("{:>5} {kind} {call_type} {}{ended}", r.id.0, self.index.label(&r.path)));
            out.push(json!({"id": r.id.0, "kind": kind, "call_type": call_type, "path": r.path.to_string(),
                "names": self.index.names(&r.path), "outcome": outcome}));
        }
        let mut f = Map::new();
        f.insert("records".into(), J::Array(out));
        let text = if lines.is_empty() { "no execution history".to_string() } else { lines.join("\n") };
        (f, text)
    }

    /// End of the session: a running machine is stopped and waited for (its preemption handlers run).
    fn quit(&self) {
        if alive(&self.engine) {
            let _ = self.engine.stop();
        }
        let _ = self.engine.join(Some(self.grace + Duration::from_secs(5)));
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::StateType;
    use rafcon_model::builder::Builder;

    /// root → Init, Counter (a hierarchy with Count and Check), Report; Count also at the root.
    fn machine() -> StateMachine {
        let mut b = Builder::new(StateType::Hierarchy, "debugged");
        let root = b.root();
        for n in ["Init", "Report", "Count"] {
            let _ = b.state(&root, StateType::Execution, n);
        }
        if let Ok(h) = b.state(&root, StateType::Hierarchy, "Counter") {
            let _ = b.state(&h, StateType::Execution, "Count");
            let _ = b.state(&h, StateType::Execution, "Check");
        }
        b.finish()
    }

    fn names_of(idx: &StateIndex, r: Result<StatePath, CommandError>) -> Result<String, String> {
        r.map(|p| idx.names(&p).to_string()).map_err(|e| e.to_string())
    }

    #[test]
    fn paths_resolve_by_ids_names_and_unique_names_anywhere() {
        let sm = machine();
        let idx = StateIndex::new(&sm);
        let check = idx.resolve("Counter/Check").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(idx.names(&check), "debugged/Counter/Check");
        // the same state by ids from the root, by ids below the root, with the root's name, or alone
        let below: Vec<&str> = check.ids()[1..].iter().map(|i| i.as_str()).collect();
        assert_eq!(idx.resolve(&check.to_string()).ok(), Some(check.clone()));
        assert_eq!(idx.resolve(&below.join("/")).ok(), Some(check.clone()));
        assert_eq!(idx.resolve("debugged/Counter/Check").ok(), Some(check.clone()));
        assert_eq!(idx.resolve("Check").ok(), Some(check.clone()));
        assert_eq!(names_of(&idx, idx.resolve("Count")), Ok("debugged/Count".into()), "from the root first");
    }

    #[test]
    fn unknown_and_ambiguous_paths_are_named_in_the_error() {
        let sm = machine();
        let idx = StateIndex::new(&sm);
        let e = idx.resolve("Counter/Nope").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("no state matches \"Counter/Nope\""), "{e}");
        assert!(matches!(idx.resolve("a//b"), Err(CommandError::Path(LookupError::Empty))));
        let mut b = Builder::from_machine(sm);
        let root = b.root();
        let _ = b.state(&root, StateType::Execution, "Init");
        let sm = b.finish();
        let idx = StateIndex::new(&sm);
        let e = idx.resolve("Init").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("matches several states") && e.matches("debugged/Init").count() == 2, "{e}");
    }

    #[test]
    fn commands_parse_with_their_arguments_and_bad_lines_are_errors() {
        assert_eq!(
            parse_command("break Counter/Done? (n ≥ limit)").ok(),
            Some(Command::Break("Counter/Done? (n ≥ limit)".into()))
        );
        assert_eq!(
            parse_command("gvm x = {\"a\": 1}").ok(),
            Some(Command::Gvm(Some(("x".into(), Some("{\"a\": 1}".into())))))
        );
        assert_eq!(parse_command("gvm x").ok(), Some(Command::Gvm(Some(("x".into(), None)))));
        assert_eq!(parse_command("wait 2.5").ok(), Some(Command::Wait(Some(Duration::from_millis(2500)))));
        assert_eq!(parse_command("delete").ok(), Some(Command::Delete(None)));
        assert!(matches!(parse_command("wait -1"), Err(CommandError::BadArgument(_))));
        assert!(matches!(parse_command("wait NaN"), Err(CommandError::BadArgument(_))));
        assert!(matches!(parse_command("break"), Err(CommandError::Usage(_))));
        assert!(matches!(parse_command("step 3"), Err(CommandError::BadArgument(_))));
        assert!(matches!(parse_command("jump"), Err(CommandError::Unknown(_))));
        assert!(matches!(parse_json_value("{oops"), Err(CommandError::BadJson(_))));
    }
}
