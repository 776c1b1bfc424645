//! The options and types the engine's users and its own modules share: how an engine is set up
//! (`EngineConfig`) and a run started (`StartOptions`), how a run ended, and the errors of the engine's
//! seams. A leaf: it names no module that runs anything.

use crate::events::RunId;
use crate::history::RecordConsumer;
use crate::replay::Replay;
use crate::status::{EngineMode, LogLevel, StateStatus};
use rafcon_model::{Applied, Edit, Outcome, State, StatePath, StateType, Value};
use std::sync::Arc;
use std::time::Duration;

/// Settings of an engine.
#[derive(Clone, Debug)]
pub struct EngineConfig {
    /// How long a preempted script may keep running before the engine asks the script host to interrupt
    /// it (and again after each further period).
    pub escalation_grace: Duration,
    /// Keep the execution history in memory (RAFCON's `IN_MEMORY_EXECUTION_HISTORY_ENABLE`, on by default).
    pub in_memory_history: bool,
    /// Receives every history record (also with the in-memory history off): the file history.
    pub record_consumer: Option<RecordConsumer>,
    /// RAFCON's `SCRIPT_RECOMPILATION_ON_STATE_EXECUTION` (on by default): each run of a state gets fresh
    /// script module globals. Off: a state's module is made once per run of the machine and its globals
    /// persist between the state's runs.
    pub recompile_scripts: bool,
    /// Log lines below this level are not published.
    pub log_level: LogLevel,
    /// Events kept for subscribers that read late.
    pub event_capacity: usize,
    /// Stack size of each concurrency branch's thread (threads are reused by later branches).
    pub branch_stack_size: usize,
    /// Stack size of the thread that runs the root.
    pub root_stack_size: usize,
    /// How often a container waiting for a missing transition re-checks the model (RAFCON: 3 s); it is
    /// also woken by every live edit.
    pub wait_recheck: Duration,
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            escalation_grace: Duration::from_secs(2),
            in_memory_history: true,
            record_consumer: None,
            recompile_scripts: true,
            log_level: LogLevel::VERBOSE,
            event_capacity: 1 << 12,
            branch_stack_size: 8 << 20,
            root_stack_size: 256 << 20,
            wait_recheck: Duration::from_secs(3),
        }
    }
}

/// How to start a run.
#[derive(Clone, Debug, Default)]
pub struct StartOptions {
    /// A custom entry point (spec 5.10.1): a path of state ids from the root, e.g. `ROOT/A/B`.
    pub start_from: Option<StatePath>,
    /// Values for the root's inputs by port name, instead of their defaults.
    pub inputs: Vec<(String, Value)>,
    /// Start from a recorded history point (spec 5.10.2): `start_from` is the recorded state; the run holds
    /// right before it (mode `RUN_TO_SELECTED_STATE`), its containers' scoped data restored.
    pub replay: Option<Replay>,
    /// How the run goes: to its end, or holding (step mode, run to, run the selected state).
    pub mode: StartMode,
}

/// How a run starts (spec 5.10): the commands that start a stopped machine.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum StartMode {
    /// Run to the end.
    #[default]
    Run,
    /// Step mode: hold before the first state.
    Step,
    /// A step into, over or out that starts the machine: hold before the first state, in that mode (RAFCON's
    /// `step_into()` etc. on a stopped machine; the next step command goes on from there).
    Stepping(Step),
    /// Hold right before the state at this path.
    RunTo(StatePath),
    /// Start at the state (or the outermost concurrency state on its path), run it, then hold before its
    /// next sibling (`only`: stop instead).
    RunSelected { path: StatePath, only: bool },
}

/// Which step command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    Into,
    Over,
    Out,
}

impl Step {
    pub(crate) fn mode(self) -> EngineMode {
        match self {
            Step::Into => EngineMode::ForwardInto,
            Step::Over => EngineMode::ForwardOver,
            Step::Out => EngineMode::ForwardOut,
        }
    }
}

/// Why a control command was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("the state machine is already running ({0})")]
    AlreadyRunning(RunId),
    #[error("the state machine is not running")]
    NotRunning,
    #[error("start path {path}: {reason}")]
    BadStartPath { path: String, reason: String },
    #[error("the root state has no input named {0:?}")]
    UnknownInput(String),
    #[error("cannot start the execution thread: {0}")]
    Thread(String),
    #[error("{0}: no state has this path")]
    UnknownState(String),
    #[error("state {0} was never saved or loaded, so it has no folder to key a breakpoint by")]
    NoBreakpointKey(String),
    #[error("there is no breakpoint on {0}")]
    NoBreakpoint(String),
    #[error("execution does not hold anywhere; pause or step first")]
    NotHolding,
    #[error("the state machine runs freely; pause it first")]
    RunsFreely,
    #[error("the state machine is stopping")]
    Stopping,
    #[error("{0} needs the state machine to be stopped")]
    NotStopped(&'static str),
    #[error("{0}")]
    Unsupported(String),
}

/// Why a live edit was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LiveEditError {
    #[error("{0}")]
    Invalid(String),
    #[error("the edit would remove or retype running state {0}")]
    BreaksRunningState(StatePath),
}

/// How a run ended.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub run: RunId,
    pub outcome: Outcome,
    /// The root's output data by name (plus `error` if the root aborted with one).
    pub outputs: Vec<(String, Value)>,
    /// Forward runs of states (containers and deciders included; a state run twice counts twice).
    pub states_executed: u64,
    /// From start until the root finished.
    pub exec_time: Duration,
}

/// A running state as `active_states` reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct ActiveState {
    pub path: StatePath,
    pub name: String,
    pub state_type: StateType,
    pub status: StateStatus,
}

/// Applies an edit a script makes (see [`Engine::set_script_edit_handler`](crate::Engine::set_script_edit_handler)).
pub type EditHandler = Arc<dyn Fn(Edit) -> Result<Applied, ScriptEditError> + Send + Sync>;

/// Loads a library's content and version (see [`Engine::set_library_resolver`](crate::Engine::set_library_resolver)).
pub type LibraryResolver = Arc<dyn Fn(&str, &str) -> Result<(Arc<State>, Option<String>), LibraryError> + Send + Sync>;

/// Why an edit a script made (`ScriptContext::edit_machine`) was not applied.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScriptEditError {
    /// The engine refused it (no [`EditHandler`] is set).
    #[error(transparent)]
    Refused(#[from] LiveEditError),
    /// The [`EditHandler`] the engine's owner set refused it, saying why.
    #[error("{0}")]
    Rejected(String),
    #[error("the engine of this run is gone")]
    EngineGone,
}

impl From<String> for ScriptEditError {
    fn from(why: String) -> Self {
        ScriptEditError::Rejected(why)
    }
}

impl From<&str> for ScriptEditError {
    fn from(why: &str) -> Self {
        ScriptEditError::Rejected(why.to_string())
    }
}

/// Why a library a script asked for (`ScriptContext::library`) has no content.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LibraryError {
    #[error("library {path}/{name}: this engine was given no library paths")]
    NoResolver { path: String, name: String },
    /// The [`LibraryResolver`] could not load it, saying why.
    #[error("{0}")]
    Unresolved(String),
}

impl From<String> for LibraryError {
    fn from(why: String) -> Self {
        LibraryError::Unresolved(why)
    }
}

impl From<&str> for LibraryError {
    fn from(why: &str) -> Self {
        LibraryError::Unresolved(why.to_string())
    }
}
