//! Execution events: what the engine tells its observers (CLI, server, history writer). Published on a
//! [`Bus`](crate::Bus) that never blocks the engine.

use crate::bus::Sequenced;
use crate::ports::PortValues;
use crate::status::{EngineMode, LogLevel, StateStatus};
use rafcon_model::{Outcome, State, StatePath, StateType, Value};
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

/// Identifies one run of a machine within its engine (1, 2, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RunId(pub u64);

impl std::fmt::Display for RunId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "run {}", self.0)
    }
}

/// One event, numbered in publishing order.
#[derive(Clone, Debug)]
pub struct Event {
    pub seq: u64,
    /// Seconds since the Unix epoch.
    pub time: f64,
    /// The run it belongs to (`None` for engine-level events outside a run).
    pub run: Option<RunId>,
    pub kind: EventKind,
}

impl Sequenced for Event {
    fn seq(&self) -> u64 {
        self.seq
    }
}

/// What happened.
#[derive(Clone, Debug)]
pub enum EventKind {
    /// The engine's mode changed (numbers of spec 5.14 via [`EngineMode::number`]).
    ModeChanged { mode: EngineMode },
    /// A run started at `root` (or at the custom entry point `start_from`).
    RunStarted { root: Arc<StatePath>, start_from: Option<StatePath> },
    /// The root has finished.
    RunFinished { outcome: Outcome, states_executed: u64, exec_s: f64 },
    /// A state activation started: status [`StateStatus::Active`] (execution, decider, library) or
    /// [`StateStatus::ExecuteChildren`] (containers). `activation` numbers activations within the run
    /// (RAFCON's run id).
    StateEntered { activation: u64, path: Arc<StatePath>, state: Arc<State>, inputs: Arc<PortValues> },
    /// A state activation finished: its status is now [`StateStatus::WaitForNextState`].
    StateLeft { activation: u64, path: Arc<StatePath>, state: Arc<State>, outcome: Outcome, outputs: Arc<PortValues> },
    /// Any other status change (the parent sets a finished child `INACTIVE`).
    StatusChanged { path: Arc<StatePath>, status: StateStatus },
    /// A log line: from a script (`self.logger`, `print`) or from the engine.
    Log { path: Option<Arc<StatePath>>, level: LogLevel, logger: String, message: String },
    /// A state kept running after it was preempted, beyond the grace period; the script host was asked to
    /// interrupt it (`attempt` counts the requests).
    Escalated { path: Arc<StatePath>, after_s: f64, attempt: u32 },
    /// Execution holds right before state `path` starts: at a container's decision point (pause, step
    /// mode, a step's end, run-to) or, with `breakpoint`, at an enabled breakpoint of that state.
    Held { path: Arc<StatePath>, breakpoint: bool },
    /// A backward step took back state `path` (spec 5.12): an execution state ran `backward_execute`, a
    /// container was re-entered (or, stepped back past its first child, left).
    SteppedBack { path: Arc<StatePath>, state: Arc<State> },
}

impl EventKind {
    /// The state the event is about, if any.
    pub fn path(&self) -> Option<&Arc<StatePath>> {
        match self {
            EventKind::StateEntered { path, .. }
            | EventKind::StateLeft { path, .. }
            | EventKind::StatusChanged { path, .. }
            | EventKind::Escalated { path, .. }
            | EventKind::Held { path, .. }
            | EventKind::SteppedBack { path, .. } => Some(path),
            EventKind::Log { path, .. } => path.as_ref(),
            EventKind::RunStarted { root, .. } => Some(root),
            _ => None,
        }
    }

    /// The execution status this event puts its state in (RAFCON's monitoring sends `path@status`).
    pub fn status(&self) -> Option<StateStatus> {
        match self {
            EventKind::StateEntered { state, .. } => {
                Some(if state.state_type().is_container() { StateStatus::ExecuteChildren } else { StateStatus::Active })
            }
            EventKind::StateLeft { .. } => Some(StateStatus::WaitForNextState),
            EventKind::StatusChanged { status, .. } => Some(*status),
            _ => None,
        }
    }

    /// The state type number of spec 5.14 for state events.
    pub fn state_type(&self) -> Option<StateType> {
        match self {
            EventKind::StateEntered { state, .. } | EventKind::StateLeft { state, .. } => Some(state.state_type()),
            _ => None,
        }
    }

    /// Port values of an entered (inputs) or left (outputs) event, by name.
    pub fn named_values(&self) -> Vec<(String, Value)> {
        match self {
            EventKind::StateEntered { state, inputs, .. } => inputs.named_inputs(state),
            EventKind::StateLeft { state, outputs, .. } => outputs.named_outputs(state),
            _ => Vec::new(),
        }
    }
}

pub(crate) fn now_s() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// The event bus of one engine.
pub type EventBus = crate::bus::Bus<Event>;

pub(crate) fn publish(bus: &EventBus, run: Option<RunId>, kind: EventKind) -> u64 {
    bus.publish_with(|seq| Event { seq, time: now_s(), run, kind })
}
