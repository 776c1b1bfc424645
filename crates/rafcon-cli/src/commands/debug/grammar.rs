//! The grammar of `rafcon debug`'s command lines (gdb-like words and their arguments) and the errors a
//! command can end in.

use rafcon_engine::{ControlError, EngineMode};
use rafcon_model::{LookupError, Value};
use serde_json::Value as J;
use std::time::Duration;

/// What `help` prints.
pub(super) const HELP: &str = "\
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

/// One command line, parsed.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Command {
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
    pub(super) fn name(&self) -> &'static str {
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

pub(super) fn first_word(text: &str) -> &str {
    text.split_whitespace().next().unwrap_or("")
}

/// Why a command failed; the session goes on.
#[derive(Debug, thiserror::Error)]
pub(super) enum CommandError {
    #[error("unknown command {0:?}; `help` lists the commands")]
    Unknown(String),
    #[error("usage: {0}")]
    Usage(&'static str),
    #[error("{0}")]
    BadArgument(String),
    #[error(transparent)]
    Path(#[from] LookupError),
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A step was asked for while execution does not hold.
    #[error("execution does not hold anywhere (mode {}); `pause` first, or `wait` until it holds", .0.name())]
    NotHolding(EngineMode),
    #[error("{0} has not run yet in this session")]
    NotRunYet(String),
    #[error("not a JSON value: {0}")]
    BadJson(String),
    #[error("there is no global variable {0:?}")]
    NoVariable(String),
    #[error("nothing to wait for: start the machine first")]
    NothingToWaitFor,
    #[error("execution neither held nor ended within {} s", .0.as_secs_f64())]
    Timeout(Duration),
    #[error("interrupted")]
    Interrupted,
}

pub(super) fn parse_command(line: &str) -> Result<Command, CommandError> {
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
pub(super) fn parse_json_value(text: &str) -> Result<Value, CommandError> {
    let j: J = serde_json::from_str(text).map_err(|e| CommandError::BadJson(format!("{text}: {e}")))?;
    serde_json::from_value::<Value>(j).map_err(|e| CommandError::BadJson(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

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
