//! An engine's events forwarded into the hub as protocol events (one forwarder thread per engine, see
//! `engine_exec`), with the machine's view updated in the same step, and its log lines: all to the
//! server's terminal, at most [`LOG_EVENTS_PER_SECOND`] to clients.

use crate::Server;
use crate::hub::World;
use crate::protocol::{self, Event, ExecutionView, HeldView};
use rafcon_engine::{Engine, EventKind};
use std::sync::Weak;

/// How many log lines of one machine per second go to clients; the server's terminal gets all of them.
pub const LOG_EVENTS_PER_SECOND: u32 = 500;

/// Where one machine's log lines go: every line to the server's stderr (in RAFCON's format, written in
/// batches of whole lines), at most [`LOG_EVENTS_PER_SECOND`] to clients — so that a script printing a
/// million lines neither floods the event ring (and with it the events clients need) nor loses a line.
#[derive(Default)]
pub(crate) struct LogOutput {
    terminal: Vec<u8>,
    window: Option<std::time::Instant>,
    sent: u32,
    skipped: u64,
}

impl LogOutput {
    pub(crate) fn write_terminal(&mut self) {
        if !self.terminal.is_empty() {
            use std::io::Write;
            let _ = std::io::stderr().lock().write_all(&self.terminal);
            self.terminal.clear();
        }
    }

    /// Whether a line may go to clients now; announces the lines held back before it.
    fn admit(&mut self, server: &Server, id: &str) -> bool {
        let now = std::time::Instant::now();
        if self.window.is_none_or(|w| now.duration_since(w) >= std::time::Duration::from_secs(1)) {
            self.window = Some(now);
            self.sent = 0;
            self.announce_skipped(server, id);
        }
        if self.sent < LOG_EVENTS_PER_SECOND {
            self.sent += 1;
            true
        } else {
            self.skipped += 1;
            false
        }
    }

    fn announce_skipped(&mut self, server: &Server, id: &str) {
        if self.skipped > 0 {
            let n = std::mem::take(&mut self.skipped);
            let message = format!(
                "{n} log line(s) not sent to clients (more than {LOG_EVENTS_PER_SECOND} a second); the server's terminal shows all of them"
            );
            let event = Event::Log {
                machine_id: id.to_string(),
                path: None,
                level: "WARNING".into(),
                logger: "rafcon.server".into(),
                message,
                time: None,
                skipped: Some(n),
            };
            server.hub.publish(event, |_| {});
        }
    }
}

/// One engine event as protocol events, with the view updated in the same step.
pub(crate) fn forward(
    server: &Server,
    id: &str,
    ev: &rafcon_engine::Event,
    engine: &Weak<Engine>,
    logs: &mut LogOutput,
) {
    match &ev.kind {
        EventKind::RunFinished { .. } => logs.announce_skipped(server, id),
        EventKind::Log { level, logger, message, .. } => {
            if *level >= rafcon_engine::LogLevel::INFO {
                use std::io::Write;
                let time = rafcon_format::utc_time(ev.time as i64);
                let _ = writeln!(logs.terminal, "{time}: {:>8} - {logger}:  {message}", level.name());
                if logs.terminal.len() > 64 * 1024 {
                    logs.write_terminal();
                }
            }
            if !logs.admit(server, id) {
                return;
            }
        }
        _ => {}
    }
    let outputs = || {
        let result = engine.upgrade()?.join(Some(std::time::Duration::from_millis(200)))?;
        Some(protocol::values(result.outputs))
    };
    let stopped = matches!(&ev.kind, EventKind::ModeChanged { mode } if !mode.is_running());
    for event in Event::of_engine(id, ev, outputs) {
        let machine_id = id.to_string();
        let view = |w: &mut World| {
            if let Some(m) = w.machines.get_mut(&machine_id) {
                update_view(&mut m.execution, &event, stopped);
            }
        };
        server.hub.publish(&event, view);
    }
}

/// What an execution event changes in the machine's view (`stopped`: the engine's new mode is no running one).
fn update_view(execution: &mut ExecutionView, event: &Event, stopped: bool) {
    match event {
        Event::ExecutionMode { mode, mode_number, .. } => {
            execution.mode = mode.clone();
            execution.mode_number = *mode_number;
            if stopped {
                execution.active_states.clear();
                execution.held = None;
            }
        }
        Event::RunStarted { run_id, .. } => {
            execution.run_id = run_id.clone();
            execution.active_states.clear();
        }
        Event::RunFinished { .. } => execution.active_states.clear(),
        Event::StateEntered { path, .. } => {
            execution.active_states.insert(path.to_string());
            execution.held = None;
        }
        Event::StateLeft { path, .. } => {
            execution.active_states.remove(&path.to_string());
        }
        Event::Held { path, breakpoint, .. } => {
            execution.held = Some(HeldView { path: path.to_string(), breakpoint: *breakpoint });
        }
        _ => {}
    }
}
