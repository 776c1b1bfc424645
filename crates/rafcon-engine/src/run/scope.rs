//! What one run shares with the scripts it runs (through `ScriptContext`): its events and log, the global
//! variables, the live model, its history, the controller, the editor, the root activation and a way to
//! stop. It names nothing that runs states, so that the script host's side can see it.

use crate::activation::Activation;
use crate::bus::lock;
use crate::control::Controller;
use crate::editor::ScriptEditor;
use crate::events::{self, EventBus, EventKind, RunId};
use crate::gvm::GlobalVariableManager;
use crate::history::History;
use crate::options::EngineConfig;
use crate::status::LogLevel;
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{Outcome, StateMachine, StatePath};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, RwLock};

/// Logger name of the engine's own log lines.
pub(crate) const ENGINE_LOGGER: &str = "rafcon.engine";

/// How a run is stopped as the engine's `stop` stops it.
pub(crate) type StopHook = Arc<dyn Fn() + Send + Sync>;

/// The parts of a run its scripts reach.
pub(crate) struct RunScope {
    pub run: RunId,
    /// Unique among all runs of all engines of the process (script hosts key per-run data by it).
    pub uid: u64,
    pub events: Arc<EventBus>,
    pub gvm: Arc<GlobalVariableManager>,
    pub model: Arc<RwLock<StateMachine>>,
    pub history: Option<Arc<History>>,
    pub config: EngineConfig,
    pub script_files: Arc<FxHashMap<StatePath, PathBuf>>,
    pub editor: Arc<ScriptEditor>,
    pub controller: Arc<Controller>,
    pub root: Mutex<Option<Arc<Activation>>>,
    pub stop_hook: Mutex<Option<StopHook>>,
    /// Kept by the engine across runs (spec 4.4 `final_outcome`).
    pub final_outcomes: Arc<FinalOutcomes>,
}

impl RunScope {
    pub fn emit(&self, kind: EventKind) {
        events::publish(&self.events, Some(self.run), kind);
    }

    pub fn log(&self, path: Option<&Arc<StatePath>>, level: LogLevel, message: String) {
        if level >= self.config.log_level {
            self.emit(EventKind::Log { path: path.cloned(), level, logger: ENGINE_LOGGER.into(), message });
        }
    }

    pub fn set_stop_hook(&self, hook: StopHook) {
        *lock(&self.stop_hook) = Some(hook);
    }

    /// Stops the whole run as the engine's `stop` does (asked by a script).
    pub fn request_stop(&self) {
        let hook = lock(&self.stop_hook).clone();
        if let Some(h) = hook {
            h();
        }
    }
}

/// The final outcome of every container, library state and root state, by path, kept by the engine
/// across runs (RAFCON keeps `final_outcome` on its state objects until they finish again).
#[derive(Default)]
pub(crate) struct FinalOutcomes(Mutex<FxHashMap<Arc<StatePath>, Outcome>>);

impl FinalOutcomes {
    pub fn remember(&self, path: &Arc<StatePath>, outcome: Outcome) {
        lock(&self.0).insert(path.clone(), outcome);
    }

    pub fn get(&self, path: &StatePath) -> Option<Outcome> {
        lock(&self.0).get(path).cloned()
    }
}
