//! Execution through `rafcon-engine`: one engine per open machine (created on its first run), its events
//! forwarded into the hub as protocol events, the process's global variables shared by all machines.

use crate::Server;
use crate::commands::{Caller, CmdResult, CommandError};
use crate::execution::Execution;
use crate::hub::{BreakpointView, World, to_text};
use crate::lock;
use rafcon_engine::{
    Engine, EngineConfig, Event, EventKind, GlobalVariableManager, GvmChangeKind, Record, RecordKind, ScriptHost,
    SetOptions, StartOptions,
};
use rafcon_model::{Edit, LookupError, StateLookup, StatePath, Value};
use serde_json::{Value as J, json};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, Weak};

pub struct EngineExecution {
    host: Arc<dyn ScriptHost>,
    gvm: Arc<GlobalVariableManager>,
    config: EngineConfig,
    engines: Mutex<HashMap<String, Arc<Engine>>>,
    /// Set on the first command: the forwarders publish into this server's hub.
    server: Mutex<Option<Weak<Server>>>,
    control: ControlThread,
}

type Job = Box<dyn FnOnce() + Send>;

/// A thread at normal priority on which engines are created and started, so that their threads do not
/// inherit the lower priority of the server's threads (see `priority`).
struct ControlThread {
    jobs: Mutex<std::sync::mpsc::Sender<Job>>,
}

impl ControlThread {
    fn new() -> ControlThread {
        let (tx, rx) = std::sync::mpsc::channel::<Job>();
        // If the thread cannot be started, `rx` is dropped and every `run` reports it.
        let _ = std::thread::Builder::new().name("engine-control".into()).spawn(move || {
            while let Ok(job) = rx.recv() {
                job();
            }
        });
        ControlThread { jobs: Mutex::new(tx) }
    }

    /// Runs `f` on the control thread and waits for its result.
    fn run<R: Send + 'static>(&self, f: impl FnOnce() -> R + Send + 'static) -> Result<R, CommandError> {
        let gone = || CommandError::new("engine_error", "the engine control thread is not running");
        let (rtx, rrx) = std::sync::mpsc::channel();
        lock(&self.jobs)
            .send(Box::new(move || {
                let _ = rtx.send(f());
            }))
            .map_err(|_| gone())?;
        rrx.recv().map_err(|_| gone())
    }
}

/// A value as the protocol carries it (RAFCON's JSON conventions, docs/protocol.md section 3).
pub fn value_json(v: &Value) -> J {
    serde_json::to_value(v).unwrap_or(J::Null)
}

fn named(values: Vec<(String, Value)>) -> J {
    J::Object(values.into_iter().map(|(k, v)| (k, value_json(&v))).collect())
}

fn outcome_json(o: &rafcon_model::Outcome) -> J {
    json!({"id": o.id.0, "name": o.name})
}

impl EngineExecution {
    pub fn new(host: Arc<dyn ScriptHost>, gvm: Arc<GlobalVariableManager>, config: EngineConfig) -> EngineExecution {
        EngineExecution {
            host,
            gvm,
            config,
            engines: Mutex::new(HashMap::new()),
            server: Mutex::new(None),
            control: ControlThread::new(),
        }
    }

    /// Remembers the server and starts forwarding global-variable changes (once).
    fn attach(&self, server: &Arc<Server>) {
        let mut s = lock(&self.server);
        if s.is_some() {
            return;
        }
        *s = Some(Arc::downgrade(server));
        let initial: Vec<(String, J)> = self.gvm.snapshot().into_iter().map(|(k, v)| (k, value_json(&v))).collect();
        server.hub.update(|w| w.global_variables = initial.into_iter().collect());
        let mut sub = self.gvm.changes().subscribe(self.gvm.changes().next_seq());
        let weak = Arc::downgrade(server);
        let gvm = self.gvm.clone();
        std::thread::Builder::new()
            .name("gvm-events".into())
            .spawn(move || {
                crate::priority::lower_this_thread();
                loop {
                    let Some(server) = weak.upgrade() else { return };
                    let next = sub.next_timeout(std::time::Duration::from_millis(200));
                    match next {
                        Ok(Some(change)) => {
                            let name = change.key.clone();
                            match change.kind {
                                GvmChangeKind::Deleted => {
                                    server.hub.publish(json!({"kind": "global_variable", "name": name, "deleted": true}), |w| {
                                        w.global_variables.remove(&name);
                                    });
                                }
                                _ => {
                                    let value = gvm.get(&name).map(|v| value_json(&v)).unwrap_or(J::Null);
                                    let v2 = value.clone();
                                    server.hub.publish(json!({"kind": "global_variable", "name": name, "value": value, "deleted": false}), |w| {
                                        w.global_variables.insert(name.clone(), v2);
                                    });
                                }
                            }
                        }
                        Ok(None) => {}
                        Err(lagged) => {
                            // Too far behind: publish the whole table as it is now.
                            sub = gvm.changes().subscribe(lagged.resume_from);
                            let all: Vec<(String, J)> = gvm.snapshot().into_iter().map(|(k, v)| (k, value_json(&v))).collect();
                            for (k, v) in all {
                                let v2 = v.clone();
                                server.hub.publish(json!({"kind": "global_variable", "name": k, "value": v, "deleted": false}), |w| {
                                    w.global_variables.insert(k.clone(), v2);
                                });
                            }
                        }
                    }
                }
            })
            .ok();
    }

    /// The engine of a machine, created with the machine's shared model on first use.
    fn engine(&self, server: &Arc<Server>, machine_id: &str) -> Result<Arc<Engine>, CommandError> {
        self.attach(server);
        if let Some(e) = lock(&self.engines).get(machine_id) {
            return Ok(e.clone());
        }
        let entry = server
            .machines
            .get(machine_id)
            .ok_or_else(|| CommandError::new("not_found", format!("no open machine {machine_id:?}")))?;
        let (model, folders) = {
            let g = entry.lock().unwrap_or_else(|e| e.into_inner());
            (g.sm.clone(), g.folders.clone())
        };
        let (host, gvm, config) = (self.host.clone(), self.gvm.clone(), self.config.clone());
        let weak_server = Arc::downgrade(server);
        let id = machine_id.to_string();
        let engine = self.control.run(move || -> Result<Arc<Engine>, String> {
            let engine = Arc::new(Engine::with_shared_model(model, host, gvm, config));
            engine.set_state_folders(folders);
            engine.prepare_scripts();
            // Edits made by the machine's scripts go through the server like every client's edit.
            let (edits_server, edits_id) = (weak_server.clone(), id.clone());
            engine.set_script_edit_handler(Arc::new(move |edit| {
                let server = edits_server.upgrade().ok_or("the server is shutting down")?;
                Ok(crate::commands::script_edit(&server, &edits_id, edit)?)
            }));
            engine.set_dialogs(Arc::new(crate::dialogs::ServerDialogs::new(weak_server.clone(), &id)));
            let libs_server = weak_server.clone();
            engine.set_library_resolver(Arc::new(move |path: &str, name: &str| {
                let server = libs_server.upgrade().ok_or("the server is shutting down")?;
                server.load_library_now(path, name).map_err(|e| e.message.into())
            }));
            // Paced: a script whose output this thread cannot keep up with waits for it.
            let events = engine.subscribe_paced();
            let weak_engine = Arc::downgrade(&engine);
            std::thread::Builder::new()
                .name(format!("events-{id}"))
                .spawn(move || {
                    crate::priority::lower_this_thread();
                    let mut logs = LogOutput::default();
                    loop {
                        let ev = match events.try_recv() {
                            Ok(ev) => ev,
                            Err(_) => {
                                logs.write_terminal();
                                match events.recv() {
                                    Ok(ev) => ev,
                                    Err(_) => return,
                                }
                            }
                        };
                        let Some(server) = weak_server.upgrade() else { return };
                        forward(&server, &id, &ev, &weak_engine, &mut logs);
                    }
                })
                .map_err(|e| e.to_string())?;
            Ok(engine)
        });
        let engine = engine?.map_err(|e| CommandError::new("io_error", e))?;
        lock(&self.engines).insert(machine_id.to_string(), engine.clone());
        Ok(engine)
    }

    /// Refuses to run a machine with errors (a running one may be stepped on).
    fn check_startable(&self, server: &Arc<Server>, machine_id: &str) -> Result<(), CommandError> {
        if self.existing(machine_id).is_some_and(|e| e.mode().is_running()) {
            return Ok(());
        }
        let errors = crate::problems::errors_now(server, machine_id)
            .ok_or_else(|| CommandError::new("not_found", format!("no open machine {machine_id:?}")))?;
        if errors.is_empty() {
            return Ok(());
        }
        Err(CommandError {
            code: "invalid_machine",
            message: format!("the machine has {} error(s): {}", errors.len(), errors[0].message),
            details: serde_json::to_value(&errors).ok(),
        })
    }

    fn existing(&self, machine_id: &str) -> Option<Arc<Engine>> {
        lock(&self.engines).get(machine_id).cloned()
    }
}

fn set_mode(w: &mut World, id: &str, mode: &str, number: u8) {
    if let Some(m) = w.machines.get_mut(id) {
        m.execution.mode = mode.to_string();
        m.execution.mode_number = number;
    }
}

/// How many log lines of one machine per second go to clients; the server's terminal gets all of them.
pub const LOG_EVENTS_PER_SECOND: u32 = 500;

/// Where one machine's log lines go: every line to the server's stderr (in RAFCON's format, written in
/// batches of whole lines), at most [`LOG_EVENTS_PER_SECOND`] to clients — so that a script printing a
/// million lines neither floods the event ring (and with it the events clients need) nor loses a line.
#[derive(Default)]
struct LogOutput {
    terminal: Vec<u8>,
    window: Option<std::time::Instant>,
    sent: u32,
    skipped: u64,
}

impl LogOutput {
    fn write_terminal(&mut self) {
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
            server.hub.publish(
                json!({"kind": "log", "machine_id": id, "path": null, "level": "WARNING", "logger": "rafcon.server", "message": message, "skipped": n}),
                |_| {},
            );
        }
    }
}

/// One engine event as a protocol event, with the view updated in the same step.
fn forward(server: &Server, id: &str, ev: &Event, engine: &Weak<Engine>, logs: &mut LogOutput) {
    let run = ev.run.map(|r| format!("r{}", r.0));
    let path_str = |p: &StatePath| p.to_string();
    let id_owned = id.to_string();
    match &ev.kind {
        EventKind::ModeChanged { mode } => {
            let (name, number) = (mode.name(), mode.number());
            server.hub.publish(
                json!({"kind": "execution_mode", "machine_id": id, "mode": name, "mode_number": number}),
                |w| {
                    set_mode(w, &id_owned, name, number);
                    if !mode.is_running()
                        && let Some(m) = w.machines.get_mut(&id_owned)
                    {
                        m.execution.active_states.clear();
                        m.execution.held = None;
                    }
                },
            );
        }
        EventKind::RunStarted { root, start_from } => {
            let r = run.clone();
            server.hub.publish(
                json!({"kind": "run_started", "machine_id": id, "run_id": run, "root": root.to_string(), "start_from": start_from.as_ref().map(path_str)}),
                |w| {
                    if let Some(m) = w.machines.get_mut(&id_owned) {
                        m.execution.run_id = r;
                        m.execution.active_states.clear();
                    }
                },
            );
        }
        EventKind::RunFinished { outcome, states_executed, exec_s } => {
            logs.announce_skipped(server, id);
            let outputs = engine
                .upgrade()
                .and_then(|e| e.join(Some(std::time::Duration::from_millis(200))))
                .map(|r| named(r.outputs))
                .unwrap_or(J::Null);
            server.hub.publish(
                json!({"kind": "run_finished", "machine_id": id, "run_id": run, "outcome": outcome_json(outcome), "outputs": outputs, "states_executed": states_executed, "exec_s": exec_s}),
                |w| {
                    if let Some(m) = w.machines.get_mut(&id_owned) {
                        m.execution.active_states.clear();
                    }
                },
            );
        }
        EventKind::StateEntered { activation, path, state, .. } => {
            let p = path.to_string();
            let status = ev.kind.status().map(|s| s.number());
            let body = json!({
                "kind": "state_entered", "machine_id": id, "path": p, "name": state.name,
                "state_type": state.state_type().class_name(), "state_type_number": state.state_type().number(),
                "status": status, "run_id": run, "activation": activation, "inputs": named(ev.kind.named_values()),
                "time": ev.time,
            });
            server.hub.publish_text(to_text(&body), |w| {
                if let Some(m) = w.machines.get_mut(&id_owned) {
                    m.execution.active_states.insert(p);
                    m.execution.held = None;
                }
            });
        }
        EventKind::StateLeft { activation, path, outcome, .. } => {
            let p = path.to_string();
            let body = json!({
                "kind": "state_left", "machine_id": id, "path": p, "outcome": outcome_json(outcome), "status": 4,
                "run_id": run, "activation": activation, "outputs": named(ev.kind.named_values()), "time": ev.time,
            });
            server.hub.publish_text(to_text(&body), |w| {
                if let Some(m) = w.machines.get_mut(&id_owned) {
                    m.execution.active_states.remove(&p);
                }
            });
        }
        EventKind::StatusChanged { path, status } => {
            server.hub.publish(json!({"kind": "state_status", "machine_id": id, "path": path.to_string(), "status": status.number(), "status_name": format!("{status:?}")}), |_| {});
        }
        EventKind::Log { path, level, logger, message } => {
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
            server.hub.publish(
                json!({"kind": "log", "machine_id": id, "path": path.as_ref().map(|p| p.to_string()), "level": level.name(), "logger": logger, "message": message, "time": ev.time}),
                |_| {},
            );
        }
        EventKind::Escalated { path, after_s, attempt } => {
            server.hub.publish(json!({"kind": "escalated", "machine_id": id, "path": path.to_string(), "after_s": after_s, "attempt": attempt}), |_| {});
        }
        EventKind::SteppedBack { path, state } => {
            server.hub.publish(json!({"kind": "stepped_back", "machine_id": id, "path": path.to_string(), "name": state.name, "run_id": run}), |_| {});
        }
        EventKind::Held { path, breakpoint, inputs, .. } => {
            let p = path.to_string();
            let values = inputs.as_ref().map(|_| named(ev.kind.named_values()));
            if *breakpoint {
                server
                    .hub
                    .publish(json!({"kind": "breakpoint_hit", "machine_id": id, "path": p, "inputs": values}), |_| {});
            }
            let body = json!({"kind": "held", "machine_id": id, "path": p, "breakpoint": breakpoint, "inputs": values});
            let held = crate::hub::HeldView { path: p, breakpoint: *breakpoint };
            server.hub.publish(body, |w| {
                if let Some(m) = w.machines.get_mut(&id_owned) {
                    m.execution.held = Some(held);
                }
            });
        }
    }
}

/// The breakpoints of an engine by state path: a breakpoint of a library state stands for each use.
fn breakpoint_views(engine: &Engine) -> Vec<BreakpointView> {
    let mut out = Vec::new();
    for b in engine.breakpoints() {
        for p in engine.breakpoint_paths(&b.key) {
            out.push(BreakpointView { path: p.to_string(), enabled: b.enabled });
        }
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

/// A history record as the protocol carries it.
pub fn record_json(r: &Record) -> J {
    let mut j = json!({
        "id": r.id.0,
        "prev": r.prev.map(|p| p.0),
        "path": r.path.to_string(),
        "name": r.state.name,
        "state_type": r.state.state_type().class_name(),
        "activation": r.activation,
        "time": r.time,
    });
    match &r.kind {
        RecordKind::Start => j["kind"] = json!("start"),
        RecordKind::Call(ct) => {
            j["kind"] = json!("call");
            j["call_type"] = json!(ct.name());
            j["inputs"] = named(r.data.named_inputs(&r.state));
        }
        RecordKind::Return(ct, _) => {
            j["kind"] = json!("return");
            j["call_type"] = json!(ct.name());
            j["outputs"] = named(r.data.named_outputs(&r.state));
            j["outcome"] = r.outcome().map(|o| outcome_json(&o)).unwrap_or(J::Null);
        }
        RecordKind::Concurrency(branches) => {
            j["kind"] = json!("concurrency");
            j["branches"] =
                J::Array(branches.iter().map(|(s, first)| json!({"state_id": s.as_str(), "first": first.0})).collect());
        }
    }
    j
}

fn str_field<'a>(msg: &'a J, name: &str) -> Result<&'a str, CommandError> {
    msg.get(name)
        .and_then(J::as_str)
        .ok_or_else(|| CommandError::new("bad_request", format!("field `{name}` is required (a string)")))
}

/// A state path field of an execution command, resolved against the machine as every command resolves
/// typed paths (`rafcon_model::StateLookup`: ids, names or a mix; a wrong one gets the closest suggested).
fn path_field(server: &Server, machine_id: &str, msg: &J, name: &str) -> Result<Option<StatePath>, CommandError> {
    match msg.get(name) {
        None | Some(J::Null) => Ok(None),
        Some(J::String(s)) => {
            let entry = server
                .machines
                .get(machine_id)
                .ok_or_else(|| CommandError::new("not_found", format!("no open machine {machine_id:?}")))?;
            let lookup = {
                let g = entry.lock().unwrap_or_else(|e| e.into_inner());
                let sm = g.sm.read().unwrap_or_else(|e| e.into_inner());
                StateLookup::new(&sm)
            };
            lookup.resolve(s).map(Some).map_err(|e| match e {
                LookupError::NotFound { .. } => CommandError::new("not_found", format!("field `{name}`: {e}")),
                _ => CommandError::new("bad_request", format!("field `{name}`: {e}")),
            })
        }
        Some(_) => Err(CommandError::new("bad_request", format!("field `{name}` must be a state path string"))),
    }
}

fn control(e: rafcon_engine::ControlError) -> CommandError {
    let code = match e {
        rafcon_engine::ControlError::AlreadyRunning(_) => "already_running",
        rafcon_engine::ControlError::NotRunning => "not_running",
        rafcon_engine::ControlError::UnknownState(_) | rafcon_engine::ControlError::NoBreakpoint(_) => "not_found",
        rafcon_engine::ControlError::NoBreakpointKey(_)
        | rafcon_engine::ControlError::NotHolding
        | rafcon_engine::ControlError::RunsFreely
        | rafcon_engine::ControlError::Stopping
        | rafcon_engine::ControlError::NotStopped(_) => "refused",
        rafcon_engine::ControlError::Unsupported(_) => "not_available",
        rafcon_engine::ControlError::BadStartPath { .. } | rafcon_engine::ControlError::UnknownInput(_) => {
            "bad_request"
        }
        _ => "engine_error",
    };
    CommandError::new(code, e.to_string())
}

impl Execution for EngineExecution {
    fn command(&self, server: &Arc<Server>, caller: &Caller, cmd: &str, msg: &J) -> CmdResult {
        match cmd {
            "list_global_variables" => {
                self.attach(server);
                let vars: serde_json::Map<String, J> =
                    self.gvm.snapshot().into_iter().map(|(k, v)| (k, value_json(&v))).collect();
                Ok(json!({"global_variables": vars}))
            }
            "set_global_variable" => {
                self.attach(server);
                let name = str_field(msg, "name")?;
                let value: Value = serde_json::from_value(msg.get("value").cloned().unwrap_or(J::Null))
                    .map_err(|e| CommandError::new("bad_request", format!("field `value`: {e}")))?;
                self.gvm
                    .set_variable(name, value, SetOptions::default())
                    .map_err(|e| CommandError::new("gvm_error", e.to_string()))?;
                Ok(json!({}))
            }
            "answer_dialog" => crate::dialogs::answer(server, caller, msg),
            "delete_global_variable" => {
                self.attach(server);
                let name = str_field(msg, "name")?;
                self.gvm.delete_variable(name).map_err(|e| CommandError::new("gvm_error", e.to_string()))?;
                Ok(json!({}))
            }
            _ => {
                let machine_id = str_field(msg, "machine_id")?.to_string();
                match cmd {
                    "start" => {
                        // RAFCON's start on a running machine resumes it (spec 5.10).
                        if let Some(engine) = self.existing(&machine_id).filter(|e| e.mode().is_running()) {
                            engine.resume().map_err(control)?;
                            return Ok(json!({"run_id": null, "resumed": true}));
                        }
                        self.check_startable(server, &machine_id)?;
                        let engine = self.engine(server, &machine_id)?;
                        let start_from = path_field(server, &machine_id, msg, "start_from")?;
                        let run = self
                            .control
                            .run(move || engine.start(StartOptions { start_from, ..StartOptions::default() }))?
                            .map_err(control)?;
                        Ok(json!({"run_id": format!("r{}", run.0)}))
                    }
                    "stop" => {
                        let engine = self
                            .existing(&machine_id)
                            .ok_or_else(|| CommandError::new("not_running", "the machine is not running"))?;
                        engine.stop().map_err(control)?;
                        Ok(json!({}))
                    }
                    "pause" | "resume" => {
                        let engine = self
                            .existing(&machine_id)
                            .ok_or_else(|| CommandError::new("not_running", "the machine is not running"))?;
                        if cmd == "pause" { engine.pause() } else { engine.resume() }.map_err(control)?;
                        Ok(json!({}))
                    }
                    "step_into" | "step_over" | "step_out" | "run_to" | "run_only" | "run_selected" => {
                        self.check_startable(server, &machine_id)?;
                        let engine = self.engine(server, &machine_id)?;
                        let path = if cmd.starts_with("run_") {
                            Some(
                                path_field(server, &machine_id, msg, "path")?
                                    .ok_or_else(|| CommandError::new("bad_request", "field `path` is required"))?,
                            )
                        } else {
                            None
                        };
                        let cmd = cmd.to_string();
                        // On the control thread: a command may start a run, whose threads must not inherit
                        // the server's lower priority.
                        let started = self.control.run(move || match (cmd.as_str(), path) {
                            ("step_into", _) => engine.step_into(),
                            ("step_over", _) => engine.step_over(),
                            ("step_out", _) => engine.step_out(),
                            ("run_to", Some(p)) => engine.run_to(p),
                            ("run_only", Some(p)) => engine.run_selected(p, true).map(Some),
                            (_, Some(p)) => engine.run_selected(p, false).map(Some),
                            _ => Err(rafcon_engine::ControlError::NotRunning),
                        })?;
                        let run = started.map_err(control)?;
                        Ok(json!({"run_id": run.map(|r| format!("r{}", r.0))}))
                    }
                    "step_back" => {
                        let engine = self
                            .existing(&machine_id)
                            .ok_or_else(|| CommandError::new("not_running", "the machine is not running"))?;
                        engine.step_back().map_err(control)?;
                        Ok(json!({}))
                    }
                    "start_from_history" => {
                        self.check_startable(server, &machine_id)?;
                        let engine = self.engine(server, &machine_id)?;
                        let item = msg.get("item").and_then(J::as_u64).ok_or_else(|| {
                            CommandError::new("bad_request", "field `item` is required (a history item id)")
                        })?;
                        let current_run =
                            server.hub.view().1.machines.get(&machine_id).and_then(|m| m.execution.run_id.clone());
                        if let Some(r) = msg.get("run_id").and_then(J::as_str)
                            && current_run.as_deref() != Some(r)
                        {
                            return Err(CommandError::new(
                                "not_found",
                                format!("run {r} is not the machine's last run; only its history is kept"),
                            ));
                        }
                        let history = engine
                            .history()
                            .ok_or_else(|| CommandError::new("not_found", "the machine has no execution history"))?;
                        let (path, mut replay) = history
                            .replay_point(rafcon_engine::RecordId(item.min(u64::from(u32::MAX)) as u32))
                            .map_err(|e| CommandError::new("bad_request", e.to_string()))?;
                        replay.hold = true;
                        let opts =
                            StartOptions { start_from: Some(path), replay: Some(replay), ..StartOptions::default() };
                        let run = self.control.run(move || engine.start(opts))?.map_err(control)?;
                        Ok(json!({"run_id": format!("r{}", run.0)}))
                    }
                    "add_breakpoint" | "remove_breakpoint" | "enable_breakpoint" => {
                        let engine = self.engine(server, &machine_id)?;
                        let path = path_field(server, &machine_id, msg, "path")?
                            .ok_or_else(|| CommandError::new("bad_request", "field `path` is required"))?;
                        match cmd {
                            "add_breakpoint" => engine.add_breakpoint(&path).map(|_| ()),
                            "remove_breakpoint" => engine.remove_breakpoint(&path),
                            _ => {
                                let enabled = msg.get("enabled").and_then(J::as_bool).ok_or_else(|| {
                                    CommandError::new("bad_request", "field `enabled` is required (true or false)")
                                })?;
                                engine.enable_breakpoint(&path, enabled)
                            }
                        }
                        .map_err(control)?;
                        let list = breakpoint_views(&engine);
                        let body = json!({"kind": "breakpoints", "machine_id": machine_id, "breakpoints": list.iter().map(|b| json!({"path": b.path, "enabled": b.enabled})).collect::<Vec<_>>()});
                        server.hub.publish(body, |w| {
                            if let Some(m) = w.machines.get_mut(&machine_id) {
                                m.breakpoints = list;
                            }
                        });
                        Ok(json!({}))
                    }
                    "list_runs" => {
                        let runs: Vec<J> = self
                            .existing(&machine_id)
                            .and_then(|e| e.history().map(|h| (e.clone(), h)))
                            .map(|(e, h)| {
                                let records = h.records();
                                let started = records.first().map(|r| r.time);
                                let finished = records.last().filter(|r| matches!(r.kind, RecordKind::Return(..))).map(|r| r.time);
                                let outcome = records.last().and_then(Record::outcome).map(|o| outcome_json(&o));
                                let run = server.hub.view().1.machines.get(&machine_id).and_then(|m| m.execution.run_id.clone());
                                let _ = e;
                                vec![json!({"run_id": run, "started": started, "finished": finished, "outcome": outcome, "items": records.len()})]
                            })
                            .unwrap_or_default();
                        Ok(json!({"runs": runs}))
                    }
                    "get_history" => {
                        // Only the machine's last run is kept: any other run id is a mistake of the client.
                        let current_run =
                            server.hub.view().1.machines.get(&machine_id).and_then(|m| m.execution.run_id.clone());
                        match msg.get("run_id") {
                            None | Some(J::Null) => {}
                            Some(J::String(r)) if current_run.as_deref() == Some(r) => {}
                            Some(J::String(r)) => {
                                return Err(CommandError::new(
                                    "not_found",
                                    format!("run {r:?} is not the machine's last run; only its history is kept"),
                                ));
                            }
                            Some(_) => return Err(CommandError::new("bad_request", "field `run_id` must be a string")),
                        }
                        let records = self
                            .existing(&machine_id)
                            .and_then(|e| e.history())
                            .map(|h| h.records())
                            .unwrap_or_default();
                        Ok(json!({"items": records.iter().map(record_json).collect::<Vec<_>>()}))
                    }
                    _ => Err(CommandError::new("unknown_command", format!("{cmd} is no execution command"))),
                }
            }
        }
    }

    fn check_live_edit(&self, machine_id: &str, edit: Option<&Edit>) -> Result<(), String> {
        match (self.existing(machine_id), edit) {
            (Some(engine), Some(edit)) if engine.mode().is_running() => {
                engine.check_live_edit(edit).map_err(|e| e.to_string())
            }
            _ => Ok(()),
        }
    }

    fn model_changed(&self, machine_id: &str) {
        if let Some(engine) = self.existing(machine_id) {
            engine.notify_model_changed();
        }
    }

    fn folders_changed(&self, machine_id: &str, folders: &HashMap<StatePath, std::path::PathBuf>) {
        if let Some(engine) = self.existing(machine_id) {
            engine.set_state_folders(folders.iter().map(|(p, f)| (p.clone(), f.clone())));
        }
    }

    fn stop(&self, machine_id: &str) -> Result<(), String> {
        if let Some(engine) = lock(&self.engines).remove(machine_id)
            && engine.mode().is_running()
        {
            engine.stop().map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
