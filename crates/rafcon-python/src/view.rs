//! What a run of a held machine (a [`Doc`](crate::doc::Doc)) leaves on its states, as RAFCON's state objects
//! show it after (and while) they ran: the execution status, the last inputs and outputs, the final outcome.
//! A thread reads the engine's lossless event channel into a [`RunView`].

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafcon_engine::{Engine, EventKind, PortValues, StateStatus};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{Outcome, State, StatePath};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// The engine of a held machine and what its runs left on the states.
pub struct RunView {
    pub engine: Arc<Engine>,
    info: Mutex<RunInfo>,
    /// Signalled whenever a run's end was taken in.
    finished: Condvar,
}

/// Per state path: the status, the last inputs and outputs (with the state as it ran), the final outcome.
#[derive(Default)]
pub struct RunInfo {
    pub status: FxHashMap<StatePath, StateStatus>,
    pub final_outcome: FxHashMap<StatePath, Outcome>,
    pub inputs: FxHashMap<StatePath, (Arc<State>, Arc<PortValues>)>,
    pub outputs: FxHashMap<StatePath, (Arc<State>, Arc<PortValues>)>,
    /// The `inputs` and `outputs` dicts of a script state's last run, as its script left them (RAFCON keeps
    /// them as the state's `input_data` and `output_data`).
    pub script_dicts: FxHashMap<StatePath, ScriptDicts>,
    /// Runs finished since the view was made.
    pub finished_runs: u64,
}

/// The dicts a script ran with: `self.input_data` and `self.output_data`.
pub struct ScriptDicts {
    pub inputs: Py<PyDict>,
    pub outputs: Py<PyDict>,
}

/// Dicts of script runs not yet taken in by the view of their engine, by the address of the run's inputs
/// (the `Arc<PortValues>` of its `StateEntered`, alive until its `StateLeft` is read).
static SCRIPT_DICTS: Mutex<Option<FxHashMap<usize, ScriptDicts>>> = Mutex::new(None);

/// The script host hands over the dicts of a run that just ended (programs using the API only: the
/// `rafcon` command keeps none).
pub fn keep_script_dicts(inputs: &PortValues, dicts: ScriptDicts) {
    let mut all = SCRIPT_DICTS.lock().unwrap_or_else(PoisonError::into_inner);
    let all = all.get_or_insert_with(FxHashMap::default);
    if all.len() >= 100_000 {
        // Runs whose view went away before their states ended: nothing will take these any more.
        all.clear();
    }
    all.insert(inputs as *const PortValues as usize, dicts);
}

fn take_script_dicts(inputs: &Arc<PortValues>) -> Option<ScriptDicts> {
    let mut all = SCRIPT_DICTS.lock().unwrap_or_else(PoisonError::into_inner);
    all.as_mut()?.remove(&(Arc::as_ptr(inputs) as usize))
}

impl RunView {
    /// A view of `engine`'s runs, kept current by a thread reading its events until the engine is dropped.
    pub fn watch(engine: Arc<Engine>) -> Arc<RunView> {
        let view = Arc::new(RunView {
            engine: engine.clone(),
            info: Mutex::new(RunInfo::default()),
            finished: Condvar::new(),
        });
        let events = engine.subscribe_lossless();
        let weak = Arc::downgrade(&view);
        let forward_logs = crate::init::library_mode();
        let spawned = std::thread::Builder::new().name("rafcon-run-view".into()).spawn(move || {
            while let Ok(e) = events.recv() {
                let Some(view) = weak.upgrade() else { return };
                let mut info = view.info();
                match &e.kind {
                    EventKind::RunStarted { .. } => {
                        info.status.clear();
                    }
                    EventKind::StateEntered { path, state, inputs, .. } => {
                        let status = if state.state_type().is_container() {
                            StateStatus::ExecuteChildren
                        } else {
                            StateStatus::Active
                        };
                        info.status.insert(StatePath::clone(path), status);
                        info.inputs.insert(StatePath::clone(path), (state.clone(), inputs.clone()));
                        info.script_dicts.remove(&**path);
                    }
                    EventKind::StateLeft { path, state, outcome, outputs, .. } => {
                        info.status.insert(StatePath::clone(path), StateStatus::WaitForNextState);
                        info.final_outcome.insert(StatePath::clone(path), outcome.clone());
                        info.outputs.insert(StatePath::clone(path), (state.clone(), outputs.clone()));
                        if state.state_type().has_script()
                            && let Some(d) = info.inputs.get(&**path).and_then(|(_, i)| take_script_dicts(i))
                        {
                            info.script_dicts.insert(StatePath::clone(path), d);
                        }
                    }
                    EventKind::StatusChanged { path, status } => {
                        info.status.insert(StatePath::clone(path), *status);
                    }
                    EventKind::RunFinished { .. } => {
                        info.status.clear();
                        info.finished_runs += 1;
                        view.finished.notify_all();
                    }
                    EventKind::Log { level, logger, message, .. } if forward_logs => {
                        drop(info);
                        forward_log(*level, logger, message);
                        continue;
                    }
                    _ => {}
                }
            }
        });
        if spawned.is_err() {
            // Without the thread the view stays empty; the run itself is unaffected.
        }
        view
    }

    /// Waits (at most `timeout`) until `runs` runs have ended in the view: after `Engine::join` returned, the
    /// events of the run's end may still be on their way.
    pub fn wait_runs(&self, runs: u64, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        let mut info = self.info();
        while info.finished_runs < runs {
            let now = Instant::now();
            if now >= deadline {
                return;
            }
            info = self.finished.wait_timeout(info, deadline - now).unwrap_or_else(PoisonError::into_inner).0;
        }
    }

    pub fn info(&self) -> MutexGuard<'_, RunInfo> {
        self.info.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The lowest level of the engine's own log lines that reach Python's `logging`: INFO (as `rafcon run`
/// shows them), or the level a program set on the logger `rafcon.engine` itself. The engine's VERBOSE and
/// DEBUG lines are its own diagnostics, not RAFCON's log: a RAFCON configuration (`rafcon` at VERBOSE to
/// stdout) would print one or more per state.
static FORWARD_LEVEL: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(20);

/// Reads the level of the logger `rafcon.engine` for the run that starts now.
pub(crate) fn update_forward_level(py: Python<'_>) {
    let explicit = py
        .import("logging")
        .and_then(|l| l.getattr("getLogger")?.call1(("rafcon.engine",))?.getattr("level")?.extract::<u32>())
        .unwrap_or(0);
    let level = if explicit == 0 { 20 } else { explicit.min(u32::from(u8::MAX)) as u8 };
    FORWARD_LEVEL.store(level, std::sync::atomic::Ordering::Relaxed);
}

/// The engine's own log line, to Python's `logging` (a program using the API sees what RAFCON would log).
fn forward_log(level: rafcon_engine::LogLevel, logger: &str, message: &str) {
    if level.0 < FORWARD_LEVEL.load(std::sync::atomic::Ordering::Relaxed) {
        return;
    }
    Python::attach(|py| {
        let name = if logger.is_empty() { "rafcon.execution" } else { logger };
        let _ = py
            .import("logging")
            .and_then(|l| l.getattr("getLogger")?.call1((name,))?.call_method1("log", (level.0, message)));
    });
}
