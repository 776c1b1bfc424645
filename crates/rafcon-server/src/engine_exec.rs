//! Execution through `rafcon-engine`: one engine per open machine (created on its first run), its events
//! forwarded into the hub as protocol events, the process's global variables shared by all machines.

use crate::Server;
use crate::protocol::{
    self, BreakpointView, Command, CommandError, Done, ErrorCode, Event, GlobalVariables, History, HistoryItem,
    OutcomeRef, RunList, RunStartedReply, RunSummary,
};
use crate::protocol::{Caller, CmdResult};
use crate::server::Execution;
use crate::sync::lock;
use rafcon_engine::{
    ControlError, Engine, EngineConfig, GlobalVariableManager, GvmChangeKind, Record, RecordKind, RunId, ScriptHost,
    SetOptions, StartOptions,
};
use rafcon_model::{Edit, LookupError, StateLookup, StatePath, Value};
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
        let gone = || CommandError::new(ErrorCode::EngineError, "the engine control thread is not running");
        let (rtx, rrx) = std::sync::mpsc::channel();
        lock(&self.jobs)
            .send(Box::new(move || {
                let _ = rtx.send(f());
            }))
            .map_err(|_| gone())?;
        rrx.recv().map_err(|_| gone())
    }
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
        let initial = protocol::values(self.gvm.snapshot());
        server.hub.update(|w| w.global_variables = initial);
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
                                    let event =
                                        Event::GlobalVariable { name: name.clone(), value: None, deleted: true };
                                    server.hub.publish(event, |w| {
                                        w.global_variables.remove(&name);
                                    });
                                }
                                _ => {
                                    publish_global_variable(&server, name, gvm.get(&change.key).unwrap_or(Value::None))
                                }
                            }
                        }
                        Ok(None) => {}
                        Err(lagged) => {
                            // Too far behind: publish the whole table as it is now.
                            sub = gvm.changes().subscribe(lagged.resume_from);
                            for (name, value) in gvm.snapshot() {
                                publish_global_variable(&server, name, value);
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
            .ok_or_else(|| CommandError::not_found(format!("no open machine {machine_id:?}")))?;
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
                crate::commands::script_edit(&server, &edits_id, edit).map_err(|e| e.message.into())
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
                    let mut logs = crate::forward::LogOutput::default();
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
                        crate::forward::forward(&server, &id, &ev, &weak_engine, &mut logs);
                    }
                })
                .map_err(|e| e.to_string())?;
            Ok(engine)
        });
        let engine = engine?.map_err(|e| CommandError::new(ErrorCode::IoError, e))?;
        lock(&self.engines).insert(machine_id.to_string(), engine.clone());
        Ok(engine)
    }

    /// Refuses to run a machine with errors (a running one may be stepped on).
    fn check_startable(&self, server: &Arc<Server>, machine_id: &str) -> Result<(), CommandError> {
        if self.existing(machine_id).is_some_and(|e| e.mode().is_running()) {
            return Ok(());
        }
        let errors = server
            .errors_now(machine_id)
            .ok_or_else(|| CommandError::not_found(format!("no open machine {machine_id:?}")))?;
        if errors.is_empty() {
            return Ok(());
        }
        Err(CommandError {
            code: ErrorCode::InvalidMachine,
            message: format!("the machine has {} error(s): {}", errors.len(), errors[0].message),
            details: Some(errors),
        })
    }

    fn existing(&self, machine_id: &str) -> Option<Arc<Engine>> {
        lock(&self.engines).get(machine_id).cloned()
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

/// A state path field of an execution command, resolved against the machine as every command resolves
/// typed paths (`rafcon_model::StateLookup`: ids, names or a mix; a wrong one gets the closest suggested).
fn resolve(
    server: &Server,
    machine_id: &str,
    path: Option<&str>,
    field: &str,
) -> Result<Option<StatePath>, CommandError> {
    let Some(text) = path else { return Ok(None) };
    let entry = server
        .machines
        .get(machine_id)
        .ok_or_else(|| CommandError::not_found(format!("no open machine {machine_id:?}")))?;
    let lookup = {
        let g = entry.lock().unwrap_or_else(|e| e.into_inner());
        let sm = g.sm.read().unwrap_or_else(|e| e.into_inner());
        StateLookup::new(&sm)
    };
    lookup.resolve(text).map(Some).map_err(|e| match e {
        LookupError::NotFound { .. } => CommandError::not_found(format!("field `{field}`: {e}")),
        _ => CommandError::bad(format!("field `{field}`: {e}")),
    })
}

/// The error reply of an engine's refusal.
fn control(e: ControlError) -> CommandError {
    let code = match e {
        ControlError::AlreadyRunning(_) => ErrorCode::AlreadyRunning,
        ControlError::NotRunning => ErrorCode::NotRunning,
        ControlError::UnknownState(_) | ControlError::NoBreakpoint(_) => ErrorCode::NotFound,
        ControlError::NoBreakpointKey(_)
        | ControlError::NotHolding
        | ControlError::RunsFreely
        | ControlError::Stopping
        | ControlError::NotStopped(_) => ErrorCode::Refused,
        ControlError::Unsupported(_) => ErrorCode::NotAvailable,
        ControlError::BadStartPath { .. } | ControlError::UnknownInput(_) => ErrorCode::BadRequest,
        _ => ErrorCode::EngineError,
    };
    CommandError::new(code, e.to_string())
}

/// A `global_variable` event for a variable set to `value`.
fn publish_global_variable(server: &Server, name: String, value: Value) {
    let event = Event::GlobalVariable { name: name.clone(), value: Some(value.clone()), deleted: false };
    server.hub.publish(event, |w| {
        w.global_variables.insert(name, value);
    });
}

/// A control command that needs the machine's engine to exist (it is running or has run).
fn not_running() -> CommandError {
    CommandError::new(ErrorCode::NotRunning, "the machine is not running")
}

/// A state path field that the command needs.
fn required(path: Option<StatePath>) -> Result<StatePath, CommandError> {
    path.ok_or_else(|| CommandError::bad("field `path` is required"))
}

impl EngineExecution {
    fn start(&self, server: &Arc<Server>, machine_id: &str, start_from: Option<&str>) -> CmdResult {
        // RAFCON's start on a running machine resumes it (spec 5.10).
        if let Some(engine) = self.existing(machine_id).filter(|e| e.mode().is_running()) {
            engine.resume().map_err(control)?;
            return Ok(RunStartedReply { run_id: None, resumed: Some(true) }.into());
        }
        self.check_startable(server, machine_id)?;
        let engine = self.engine(server, machine_id)?;
        let start_from = resolve(server, machine_id, start_from, "start_from")?;
        let run = self
            .control
            .run(move || engine.start(StartOptions { start_from, ..StartOptions::default() }))?
            .map_err(control)?;
        Ok(RunStartedReply { run_id: Some(protocol::run_id(run)), resumed: None }.into())
    }

    /// Pause, resume, stop or step back a machine whose engine exists.
    fn control(&self, machine_id: &str, f: impl FnOnce(&Engine) -> Result<(), ControlError>) -> CmdResult {
        let engine = self.existing(machine_id).ok_or_else(not_running)?;
        f(&engine).map_err(control)?;
        Ok(Done {}.into())
    }

    /// A step or run command (`path`: the `path` field of `run_to`, `run_only` and `run_selected`, which
    /// need it). It may start a run: on the control thread, so that the run's threads do not inherit the
    /// server's lower priority.
    fn step(
        &self,
        server: &Arc<Server>,
        machine_id: &str,
        path: Option<&Option<String>>,
        f: impl FnOnce(&Engine, Option<StatePath>) -> Result<Option<RunId>, ControlError> + Send + 'static,
    ) -> CmdResult {
        self.check_startable(server, machine_id)?;
        let engine = self.engine(server, machine_id)?;
        let path = match path {
            Some(p) => Some(required(resolve(server, machine_id, p.as_deref(), "path")?)?),
            None => None,
        };
        let run = self.control.run(move || f(&engine, path))?.map_err(control)?;
        Ok(RunStartedReply { run_id: run.map(protocol::run_id), resumed: None }.into())
    }

    fn start_from_history(
        &self,
        server: &Arc<Server>,
        machine_id: &str,
        run_id: Option<String>,
        item: Option<u64>,
    ) -> CmdResult {
        self.check_startable(server, machine_id)?;
        let engine = self.engine(server, machine_id)?;
        let item = item.ok_or_else(|| CommandError::bad("field `item` is required (a history item id)"))?;
        if let Some(r) = run_id
            && current_run(server, machine_id).as_deref() != Some(r.as_str())
        {
            return Err(CommandError::not_found(format!(
                "run {r} is not the machine's last run; only its history is kept"
            )));
        }
        let history =
            engine.history().ok_or_else(|| CommandError::not_found("the machine has no execution history"))?;
        let (path, mut replay) = history
            .replay_point(rafcon_engine::RecordId(item.min(u64::from(u32::MAX)) as u32))
            .map_err(|e| CommandError::bad(e.to_string()))?;
        replay.hold = true;
        let opts = StartOptions { start_from: Some(path), replay: Some(replay), ..StartOptions::default() };
        let run = self.control.run(move || engine.start(opts))?.map_err(control)?;
        Ok(RunStartedReply { run_id: Some(protocol::run_id(run)), resumed: None }.into())
    }

    /// Adds, removes or enables a breakpoint and announces the machine's breakpoints.
    fn breakpoint(
        &self,
        server: &Arc<Server>,
        machine_id: &str,
        path: Option<&str>,
        f: impl FnOnce(&Engine, &StatePath) -> Result<(), CommandError>,
    ) -> CmdResult {
        let engine = self.engine(server, machine_id)?;
        let path = required(resolve(server, machine_id, path, "path")?)?;
        f(&engine, &path)?;
        let list = breakpoint_views(&engine);
        let event = Event::Breakpoints { machine_id: machine_id.to_string(), breakpoints: list.clone() };
        server.hub.publish(event, |w| {
            if let Some(m) = w.machines.get_mut(machine_id) {
                m.breakpoints = list;
            }
        });
        Ok(Done {}.into())
    }

    fn list_runs(&self, server: &Server, machine_id: &str) -> CmdResult {
        let runs = self
            .existing(machine_id)
            .and_then(|e| e.history())
            .map(|h| {
                let records = h.records();
                let started = records.first().map(|r| r.time);
                let finished = records.last().filter(|r| matches!(r.kind, RecordKind::Return(..))).map(|r| r.time);
                let outcome = records.last().and_then(Record::outcome).map(|o| OutcomeRef::from(&o));
                let run_id = current_run(server, machine_id);
                vec![RunSummary { run_id, started, finished, outcome, items: records.len() }]
            })
            .unwrap_or_default();
        Ok(RunList { runs }.into())
    }

    fn get_history(&self, server: &Server, machine_id: &str, run_id: Option<String>) -> CmdResult {
        // Only the machine's last run is kept: any other run id is a mistake of the client.
        if let Some(r) = run_id
            && current_run(server, machine_id).as_deref() != Some(r.as_str())
        {
            return Err(CommandError::not_found(format!(
                "run {r:?} is not the machine's last run; only its history is kept"
            )));
        }
        let records = self.existing(machine_id).and_then(|e| e.history()).map(|h| h.records()).unwrap_or_default();
        Ok(History { items: records.iter().map(HistoryItem::from).collect() }.into())
    }
}

/// The id of the machine's last run, as its view has it.
fn current_run(server: &Server, machine_id: &str) -> Option<String> {
    server.hub.view().1.machines.get(machine_id).and_then(|m| m.execution.run_id.clone())
}

impl Execution for EngineExecution {
    fn command(&self, server: &Arc<Server>, caller: &Caller, cmd: Command) -> CmdResult {
        match cmd {
            Command::ListGlobalVariables {} => {
                self.attach(server);
                Ok(GlobalVariables { global_variables: protocol::values(self.gvm.snapshot()) }.into())
            }
            Command::SetGlobalVariable { name, value } => {
                self.attach(server);
                self.gvm
                    .set_variable(&name, value.unwrap_or(Value::None), SetOptions::default())
                    .map_err(|e| CommandError::new(ErrorCode::GvmError, e.to_string()))?;
                Ok(Done {}.into())
            }
            Command::DeleteGlobalVariable { name } => {
                self.attach(server);
                self.gvm.delete_variable(&name).map_err(|e| CommandError::new(ErrorCode::GvmError, e.to_string()))?;
                Ok(Done {}.into())
            }
            Command::AnswerDialog { dialog_id, option, text, checked } => {
                crate::dialogs::answer(server, caller, dialog_id, option, text, checked)
            }
            Command::Start { machine_id, start_from } => self.start(server, &machine_id, start_from.as_deref()),
            Command::Stop { machine_id } => self.control(&machine_id, Engine::stop),
            Command::Pause { machine_id } => self.control(&machine_id, Engine::pause),
            Command::Resume { machine_id } => self.control(&machine_id, Engine::resume),
            Command::StepBack { machine_id } => self.control(&machine_id, Engine::step_back),
            Command::StepInto { machine_id } => self.step(server, &machine_id, None, |e, _| e.step_into()),
            Command::StepOver { machine_id } => self.step(server, &machine_id, None, |e, _| e.step_over()),
            Command::StepOut { machine_id } => self.step(server, &machine_id, None, |e, _| e.step_out()),
            Command::RunTo { machine_id, path } => self.step(server, &machine_id, Some(&path), |e, p| match p {
                Some(p) => e.run_to(p),
                None => Err(ControlError::NotRunning),
            }),
            Command::RunOnly { machine_id, path } => self.step(server, &machine_id, Some(&path), |e, p| match p {
                Some(p) => e.run_selected(p, true).map(Some),
                None => Err(ControlError::NotRunning),
            }),
            Command::RunSelected { machine_id, path } => self.step(server, &machine_id, Some(&path), |e, p| match p {
                Some(p) => e.run_selected(p, false).map(Some),
                None => Err(ControlError::NotRunning),
            }),
            Command::StartFromHistory { machine_id, run_id, item } => {
                self.start_from_history(server, &machine_id, run_id, item)
            }
            Command::AddBreakpoint { machine_id, path } => {
                self.breakpoint(server, &machine_id, path.as_deref(), |e, p| {
                    e.add_breakpoint(p).map(|_| ()).map_err(control)
                })
            }
            Command::RemoveBreakpoint { machine_id, path } => {
                self.breakpoint(server, &machine_id, path.as_deref(), |e, p| e.remove_breakpoint(p).map_err(control))
            }
            Command::EnableBreakpoint { machine_id, path, enabled } => {
                self.breakpoint(server, &machine_id, path.as_deref(), |e, p| {
                    let enabled =
                        enabled.ok_or_else(|| CommandError::bad("field `enabled` is required (true or false)"))?;
                    e.enable_breakpoint(p, enabled).map_err(control)
                })
            }
            Command::ListRuns { machine_id } => self.list_runs(server, &machine_id),
            Command::GetHistory { machine_id, run_id } => self.get_history(server, &machine_id, run_id),
            other => Err(CommandError::new(
                ErrorCode::UnknownCommand,
                format!("{} is no execution command", other.name().as_str()),
            )),
        }
    }

    fn check_live_edit(&self, machine_id: &str, edit: Option<&Edit>) -> Result<(), CommandError> {
        match (self.existing(machine_id), edit) {
            (Some(engine), Some(edit)) if engine.mode().is_running() => {
                engine.check_live_edit(edit).map_err(|e| CommandError::new(ErrorCode::EditRefused, e.to_string()))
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

    fn stop(&self, machine_id: &str) -> Result<(), CommandError> {
        if let Some(engine) = lock(&self.engines).remove(machine_id)
            && engine.mode().is_running()
        {
            engine.stop().map_err(control)?;
        }
        Ok(())
    }
}
