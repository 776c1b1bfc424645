//! What `rafcon debug` prints: engine events as readable lines or, with `--json`, as the protocol's
//! [`Event`]s (docs/protocol.md section 5, the same the server sends), and the result or error of every
//! command; and the printer thread, which remembers what `inputs` and `wait` need.

use super::lookup::StateIndex;
use crate::output;
use rafcon_engine::{Engine, EngineMode, Event as EngineEvent, EventKind, PacedReceiver, RunId};
use rafcon_model::{Outcome, StatePath, Value};
use rafcon_server::protocol::{self, Event, OutcomeRef};
use serde_json::{Map, Value as J, json};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError, Weak};
use std::thread::JoinHandle;
use std::time::Duration;

/// Where lines go: stdout, readable or JSON. Each line is written whole (the printer thread and the
/// command loop both write).
#[derive(Clone, Copy)]
pub(super) struct Out {
    pub(super) json: bool,
}

impl Out {
    pub(super) fn line(&self, j: J, text: &str) {
        if self.json {
            output::println(&j.to_string());
        } else {
            output::println(text);
        }
    }

    pub(super) fn result(&self, command: &str, fields: Map<String, J>, text: &str) {
        let mut j = Map::new();
        j.insert("type".into(), json!("result"));
        j.insert("command".into(), json!(command));
        j.insert("ok".into(), json!(true));
        j.extend(fields);
        self.line(J::Object(j), text);
    }

    pub(super) fn error(&self, command: &str, message: &str) {
        self.line(json!({"type": "error", "command": command, "message": message}), &format!("error: {message}"));
    }

    /// A protocol event, in JSON mode.
    fn event(&self, event: &Event) {
        if self.json {
            output::println(&serde_json::to_string(event).unwrap_or_default());
        }
    }
}

/// Named values as the protocol writes them.
pub(super) fn values_json(values: &[(String, Value)]) -> J {
    json!(protocol::values(values.iter().cloned()))
}

/// `{n: 3, limit: 5}`, values as Python's repr.
pub(super) fn values_text(values: &[(String, Value)]) -> String {
    let inner: Vec<String> = values.iter().map(|(k, v)| format!("{k}: {}", v.repr())).collect();
    format!("{{{}}}", inner.join(", "))
}

pub(super) fn outcome_json(o: &Outcome) -> J {
    json!(OutcomeRef::from(o))
}

/// `mode` and `mode_number`, as the `execution_mode` event has them.
pub(super) fn mode_fields(mode: EngineMode) -> Map<String, J> {
    let mut f = Map::new();
    f.insert("mode".into(), json!(mode.name()));
    f.insert("mode_number".into(), json!(mode.number()));
    f
}

/// Where execution last came to a standstill.
#[derive(Clone, Debug)]
pub(super) enum Stop {
    Held { path: Arc<StatePath>, breakpoint: bool },
    Finished { run: Option<RunId>, outcome: Outcome, states_executed: u64 },
}

#[derive(Default)]
pub(super) struct Seen {
    /// The inputs of every state's last activation, and whether it is still running.
    pub(super) inputs: HashMap<StatePath, (Vec<(String, Value)>, bool)>,
    /// The inputs of states held at a breakpoint, which they will start with.
    pub(super) upcoming: HashMap<StatePath, Vec<(String, Value)>>,
    /// The last hold or end of a run, with its event number.
    pub(super) stop: Option<(u64, Stop)>,
    /// The number of the next event to print: everything before it has been printed.
    pub(super) printed: u64,
    /// Counts Ctrl-Cs: a `wait` ends on one.
    pub(super) interrupts: u64,
    /// The printer has ended.
    pub(super) closed: bool,
}

/// What the printer saw, shared with the command loop.
#[derive(Default)]
pub(super) struct Tracker {
    seen: Mutex<Seen>,
    pub(super) changed: Condvar,
}

impl Tracker {
    pub(super) fn lock(&self) -> MutexGuard<'_, Seen> {
        self.seen.lock().unwrap_or_else(PoisonError::into_inner)
    }

    pub(super) fn update(&self, f: impl FnOnce(&mut Seen)) {
        f(&mut self.lock());
        self.changed.notify_all();
    }
}

/// The thread that prints engine events.
pub(super) struct Printer {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Printer {
    pub(super) fn start(
        events: PacedReceiver<EngineEvent>,
        out: Out,
        index: Arc<StateIndex>,
        tracker: Arc<Tracker>,
        engine: Weak<Engine>,
    ) -> Printer {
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
                            print_event(&ev, out, &index, &t, &engine);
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
    pub(super) fn finish(mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The machine id of the debugged machine in the protocol events it prints (the server's first machine's).
pub const MACHINE_ID: &str = "m1";

/// Prints an engine event: in JSON mode as the protocol's events (those the server sends), else as a
/// readable line; and remembers what `inputs` and `wait` need.
fn print_event(ev: &EngineEvent, out: Out, index: &StateIndex, tracker: &Tracker, engine: &Weak<Engine>) {
    if out.json {
        let outputs = || {
            let result = engine.upgrade()?.join(Some(Duration::from_millis(200)))?;
            Some(protocol::values(result.outputs))
        };
        for event in Event::of_engine(MACHINE_ID, ev, outputs) {
            out.event(&event);
        }
    } else if let Some(text) = event_text(ev, index) {
        output::println(&text);
    }
    match &ev.kind {
        EventKind::RunFinished { outcome, states_executed, .. } => tracker.update(|s| {
            s.stop = Some((
                ev.seq,
                Stop::Finished { run: ev.run, outcome: outcome.clone(), states_executed: *states_executed },
            ));
        }),
        EventKind::StateEntered { path, .. } => {
            let inputs = ev.kind.named_values();
            tracker.update(|s| {
                s.upcoming.remove(&**path);
                s.inputs.insert((**path).clone(), (inputs, true));
            });
        }
        EventKind::StateLeft { path, .. } => tracker.update(|s| {
            if let Some(entry) = s.inputs.get_mut(&**path) {
                entry.1 = false;
            }
        }),
        EventKind::Held { path, breakpoint, inputs, .. } => {
            // At a breakpoint the held state's inputs are known already.
            let starting = inputs.as_ref().map(|_| ev.kind.named_values());
            tracker.update(|s| {
                s.stop = Some((ev.seq, Stop::Held { path: path.clone(), breakpoint: *breakpoint }));
                if let Some(values) = starting {
                    s.upcoming.insert((**path).clone(), values);
                }
            });
        }
        _ => {}
    }
}

/// The readable line of an engine event (log lines are the `LogPrinter`'s, on stderr).
fn event_text(ev: &EngineEvent, index: &StateIndex) -> Option<String> {
    let run = ev.run.map_or(0, |r| r.0);
    Some(match &ev.kind {
        EventKind::ModeChanged { mode } => format!("◆ mode {}", mode.name()),
        EventKind::RunStarted { root, start_from } => match start_from {
            Some(p) => format!("▶ run {run} started at {}", index.label(p)),
            None => format!("▶ run {run} started: {}", index.label(root)),
        },
        EventKind::RunFinished { outcome, states_executed, exec_s } => format!(
            "● run {run} finished on outcome {} ({}) after {states_executed} states in {exec_s:.3} s",
            outcome.name, outcome.id
        ),
        EventKind::StateEntered { path, .. } => {
            let inputs = ev.kind.named_values();
            if inputs.is_empty() {
                format!("→ entered {}", index.label(path))
            } else {
                format!("→ entered {} inputs {}", index.label(path), values_text(&inputs))
            }
        }
        EventKind::StateLeft { state, outcome, .. } => {
            let outputs = ev.kind.named_values();
            let mut text = format!("← left {}: outcome {}", state.name, outcome.name);
            if !outputs.is_empty() {
                text.push_str(&format!(" outputs {}", values_text(&outputs)));
            }
            text
        }
        EventKind::Held { path, breakpoint, inputs, .. } => {
            let why = if *breakpoint { " (breakpoint)" } else { "" };
            let mut text = format!("■ holding before {}{why}", index.label(path));
            let values = ev.kind.named_values();
            if inputs.is_some() && !values.is_empty() {
                text.push_str(&format!(" inputs {}", values_text(&values)));
            }
            text
        }
        EventKind::SteppedBack { path, .. } => format!("↶ stepped back {}", index.label(path)),
        _ => return None,
    })
}
