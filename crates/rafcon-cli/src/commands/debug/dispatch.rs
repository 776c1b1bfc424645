//! What each `rafcon debug` command does to the engine, and the fields and text of its result.

use super::grammar::{Command, CommandError, HELP, parse_json_value};
use super::lookup::StateIndex;
use super::print::{Out, Stop, Tracker, mode_fields, outcome_json, values_json, values_text};
use rafcon_engine::{ControlError, Engine, EngineMode, RecordKind, RunId, StartMode, StartOptions, Step};
use rafcon_model::Value;
use rafcon_server::protocol;
use serde_json::{Map, Value as J, json};
use std::sync::{Arc, PoisonError};
use std::time::{Duration, Instant};

pub(super) struct Session {
    pub(super) engine: Arc<Engine>,
    pub(super) index: Arc<StateIndex>,
    pub(super) out: Out,
    pub(super) tracker: Arc<Tracker>,
    /// The event number just before the last command that let execution go on: `wait` waits for a hold or
    /// the end of a run from there on.
    pub(super) mark: Option<u64>,
    pub(super) inputs: Vec<(String, Value)>,
    pub(super) grace: Duration,
}

/// Whether a run is alive (started and not yet finished or stopped). The engine announces a run's end
/// before its mode becomes `FINISHED`; a run whose result is there counts as ended.
pub(super) fn alive(engine: &Engine) -> bool {
    !matches!(engine.mode(), EngineMode::Stopped | EngineMode::Finished) && engine.join(Some(Duration::ZERO)).is_none()
}

impl Session {
    pub(super) fn execute(&mut self, cmd: Command) {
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
            fields.insert("run_id".into(), json!(protocol::run_id(r)));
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
                let (path, replay) =
                    crate::commands::history::history_point(&arg).map_err(CommandError::BadArgument)?;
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
        let mut f = mode_fields(mode);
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
                f.insert("value".into(), protocol::value_json(&v));
                Ok((f, text))
            }
            Some((name, Some(text))) => {
                let v = parse_json_value(&text)?;
                gvm.set(&name, v.clone());
                let text = format!("{name} = {}", v.repr());
                f.insert("name".into(), json!(name));
                f.insert("value".into(), protocol::value_json(&v));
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
        let mut f = mode_fields(mode);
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
                f.insert("run_id".into(), json!(run.map(protocol::run_id)));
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
    pub(super) fn quit(&self) {
        if alive(&self.engine) {
            let _ = self.engine.stop();
        }
        let _ = self.engine.join(Some(self.grace + Duration::from_secs(5)));
    }
}
