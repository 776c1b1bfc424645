//! The events of docs/protocol.md section 5 (`event.kind` and its fields), and the views a snapshot carries
//! of each open machine (section 4). [`Event::of_engine`] turns an engine's event into the protocol's, for
//! the server and `rafcon debug --json` alike.

use super::value::{Values, run_id, values};
use rafcon_engine::EventKind;
use rafcon_model::{Diagnostic, Edit, Outcome, State, StatePath, Value};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::value::RawValue;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::Arc;
use ts_rs::TS;

/// An outcome as events and history items name it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct OutcomeRef {
    pub id: i64,
    pub name: String,
}

impl From<&Outcome> for OutcomeRef {
    fn from(o: &Outcome) -> OutcomeRef {
        OutcomeRef { id: o.id.0, name: o.name.clone() }
    }
}

/// How an `edit` event came about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, TS)]
#[serde(rename_all = "snake_case")]
pub enum ChangeKind {
    Edit,
    Undo,
    Redo,
}

/// An event (the `event` of `{"type": "event", "seq": N, "event": …}`). All carry `machine_id` but
/// `global_variable`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    RunStarted {
        machine_id: String,
        run_id: Option<String>,
        root: StatePath,
        start_from: Option<StatePath>,
    },
    RunFinished {
        machine_id: String,
        run_id: Option<String>,
        outcome: OutcomeRef,
        /// The root's outputs (null if the run's result could not be had).
        outputs: Option<Values>,
        states_executed: u64,
        exec_s: f64,
    },
    StateEntered {
        machine_id: String,
        path: StatePath,
        name: String,
        /// RAFCON's class name (`ExecutionState`).
        state_type: String,
        state_type_number: u8,
        /// 2 ACTIVE or 3 EXECUTE_CHILDREN.
        status: Option<u8>,
        run_id: Option<String>,
        activation: u64,
        inputs: Values,
        time: f64,
    },
    StateLeft {
        machine_id: String,
        path: StatePath,
        outcome: OutcomeRef,
        /// 4 WAIT_FOR_NEXT_STATE.
        status: u8,
        run_id: Option<String>,
        activation: u64,
        outputs: Values,
        time: f64,
    },
    StateStatus {
        machine_id: String,
        path: StatePath,
        status: u8,
        status_name: String,
    },
    Escalated {
        machine_id: String,
        path: StatePath,
        after_s: f64,
        attempt: u32,
    },
    ExecutionMode {
        machine_id: String,
        mode: String,
        mode_number: u8,
    },
    Held {
        machine_id: String,
        path: StatePath,
        breakpoint: bool,
        /// At a breakpoint: the inputs the state starts with.
        inputs: Option<Values>,
    },
    BreakpointHit {
        machine_id: String,
        path: StatePath,
        inputs: Option<Values>,
    },
    Breakpoints {
        machine_id: String,
        breakpoints: Vec<BreakpointView>,
    },
    SteppedBack {
        machine_id: String,
        path: StatePath,
        name: String,
        run_id: Option<String>,
    },
    /// A log line (`time` set), or how many were not sent (`skipped` set, logger `rafcon.server`).
    Log {
        machine_id: String,
        path: Option<StatePath>,
        level: String,
        logger: String,
        message: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        time: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        skipped: Option<u64>,
    },
    Edit {
        machine_id: String,
        change: ChangeKind,
        description: String,
        edit: Box<Edit>,
        scope: Option<StatePath>,
        /// The whole state at `scope` after the change.
        state: Option<Arc<State>>,
        model_meta: Value,
        dirty: bool,
        /// The lengths of the undo and redo lists of the user `by` after the change (each user undoes
        /// their own edits; the running machine's own edits, `by` = "script", are nobody's: both 0).
        undo_count: usize,
        redo_count: usize,
        /// The user who made the edit, undid or redid it ("script": the running machine's scripts).
        by: String,
        /// The id of the entry of the modification history the change adds (edit, redo) or takes out (undo).
        entry: u64,
    },
    MachineOpened {
        machine_id: String,
        machine: Box<Machine>,
    },
    Problems {
        machine_id: String,
        problems: Vec<Diagnostic>,
    },
    MachineClosed {
        machine_id: String,
    },
    Saved {
        machine_id: String,
        path: PathBuf,
    },
    GlobalVariable {
        name: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        value: Option<Value>,
        deleted: bool,
    },
    Dialog {
        machine_id: String,
        dialog: Dialog,
    },
    DialogClosed {
        machine_id: String,
        id: u64,
        /// `answered` or `withdrawn`.
        reason: String,
        by: Option<String>,
    },
}

impl Event {
    /// The machine the event is about (`None`: a global variable's).
    pub fn machine_id(&self) -> Option<&str> {
        use Event::*;
        match self {
            RunStarted { machine_id, .. }
            | RunFinished { machine_id, .. }
            | StateEntered { machine_id, .. }
            | StateLeft { machine_id, .. }
            | StateStatus { machine_id, .. }
            | Escalated { machine_id, .. }
            | ExecutionMode { machine_id, .. }
            | Held { machine_id, .. }
            | BreakpointHit { machine_id, .. }
            | Breakpoints { machine_id, .. }
            | SteppedBack { machine_id, .. }
            | Log { machine_id, .. }
            | Edit { machine_id, .. }
            | MachineOpened { machine_id, .. }
            | Problems { machine_id, .. }
            | MachineClosed { machine_id }
            | Saved { machine_id, .. }
            | Dialog { machine_id, .. }
            | DialogClosed { machine_id, .. } => Some(machine_id),
            GlobalVariable { .. } => None,
        }
    }

    /// The protocol's events for one event of machine `machine_id`'s engine (a hold at a breakpoint is two:
    /// `breakpoint_hit` and `held`). `outputs` gives a finished run's outputs.
    pub fn of_engine(
        machine_id: &str,
        ev: &rafcon_engine::Event,
        outputs: impl FnOnce() -> Option<Values>,
    ) -> Vec<Event> {
        let machine_id = machine_id.to_string();
        let run_id = ev.run.map(run_id);
        let named = || values(ev.kind.named_values());
        let event = match &ev.kind {
            EventKind::ModeChanged { mode } => {
                Event::ExecutionMode { machine_id, mode: mode.name().to_string(), mode_number: mode.number() }
            }
            EventKind::RunStarted { root, start_from } => {
                Event::RunStarted { machine_id, run_id, root: (**root).clone(), start_from: start_from.clone() }
            }
            EventKind::RunFinished { outcome, states_executed, exec_s } => Event::RunFinished {
                machine_id,
                run_id,
                outcome: outcome.into(),
                outputs: outputs(),
                states_executed: *states_executed,
                exec_s: *exec_s,
            },
            EventKind::StateEntered { activation, path, state, .. } => Event::StateEntered {
                machine_id,
                path: (**path).clone(),
                name: state.name.clone(),
                state_type: state.state_type().class_name().to_string(),
                state_type_number: state.state_type().number(),
                status: ev.kind.status().map(|s| s.number()),
                run_id,
                activation: *activation,
                inputs: named(),
                time: ev.time,
            },
            EventKind::StateLeft { activation, path, outcome, .. } => Event::StateLeft {
                machine_id,
                path: (**path).clone(),
                outcome: outcome.into(),
                status: rafcon_engine::StateStatus::WaitForNextState.number(),
                run_id,
                activation: *activation,
                outputs: named(),
                time: ev.time,
            },
            EventKind::StatusChanged { path, status } => Event::StateStatus {
                machine_id,
                path: (**path).clone(),
                status: status.number(),
                status_name: format!("{status:?}"),
            },
            EventKind::Log { path, level, logger, message } => Event::Log {
                machine_id,
                path: path.as_deref().cloned(),
                level: level.name().to_string(),
                logger: logger.clone(),
                message: message.clone(),
                time: Some(ev.time),
                skipped: None,
            },
            EventKind::Escalated { path, after_s, attempt } => {
                Event::Escalated { machine_id, path: (**path).clone(), after_s: *after_s, attempt: *attempt }
            }
            EventKind::SteppedBack { path, state } => {
                Event::SteppedBack { machine_id, path: (**path).clone(), name: state.name.clone(), run_id }
            }
            EventKind::Held { path, breakpoint, inputs, .. } => {
                let inputs = inputs.as_ref().map(|_| named());
                let held = Event::Held {
                    machine_id: machine_id.clone(),
                    path: (**path).clone(),
                    breakpoint: *breakpoint,
                    inputs: inputs.clone(),
                };
                if !*breakpoint {
                    return vec![held];
                }
                return vec![Event::BreakpointHit { machine_id, path: (**path).clone(), inputs }, held];
            }
        };
        vec![event]
    }
}

/// What the snapshot tells of a machine's execution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct ExecutionView {
    pub mode: String,
    pub mode_number: u8,
    pub active_states: BTreeSet<String>,
    pub run_id: Option<String>,
    /// Where execution holds (the last `held` event), until a state runs again or the run ends.
    pub held: Option<HeldView>,
}

impl Default for ExecutionView {
    fn default() -> Self {
        ExecutionView {
            mode: "STOPPED".into(),
            mode_number: 2,
            active_states: BTreeSet::new(),
            run_id: None,
            held: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct HeldView {
    pub path: String,
    pub breakpoint: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct BreakpointView {
    pub path: String,
    pub enabled: bool,
}

/// An open machine as the snapshot and `machine_opened` carry it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Machine {
    pub machine_id: String,
    pub path: Option<PathBuf>,
    pub dirty: bool,
    #[ts(as = "rafcon_model::StateMachine")]
    pub model: ModelText,
    pub execution: ExecutionView,
    pub breakpoints: Vec<BreakpointView>,
    /// The receiving user's own edits they can undo, oldest first (the next undo is the last).
    pub undo: Vec<String>,
    /// The receiving user's undone edits, the next redo last.
    pub redo: Vec<String>,
    /// The modification history: every edit in effect, of every user, oldest first.
    pub modifications: Vec<Modification>,
    pub problems: Vec<Diagnostic>,
}

/// One edit in effect in the modification history: who made it and what it did (states named by their
/// names, as paths of names).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Modification {
    /// Numbers the edits of one machine (the `entry` of `edit` events); a redone edit keeps its number.
    pub id: u64,
    /// The user ("script": the running machine's scripts).
    pub by: String,
    pub description: String,
}

/// A machine's model (docs/protocol.md section 3, "Model") serialised once per model version and shared by
/// every snapshot that carries it.
#[derive(Clone, Debug)]
pub struct ModelText(pub Arc<Box<RawValue>>);

impl PartialEq for ModelText {
    fn eq(&self, other: &ModelText) -> bool {
        self.0.get() == other.0.get()
    }
}

impl Serialize for ModelText {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for ModelText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let model = rafcon_model::StateMachine::deserialize(d)?;
        let text = serde_json::to_string(&model).map_err(serde::de::Error::custom)?;
        RawValue::from_string(text).map(|r| ModelText(Arc::new(r))).map_err(serde::de::Error::custom)
    }
}

/// A question of a running state to the operator (the `generic/dialog` libraries).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Dialog {
    /// Unique in the server's process.
    pub id: u64,
    pub machine_id: String,
    pub state_path: String,
    pub state_name: String,
    pub title: String,
    pub text: String,
    /// The buttons; the answer names one by its index.
    pub options: Vec<String>,
    /// The initial text of a text entry; null: the dialog has none.
    pub entry: Option<String>,
    pub checkboxes: Vec<String>,
}

/// One record of a run's execution history, as `get_history` answers it (docs/protocol.md, "History items").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct HistoryItem {
    pub id: u32,
    pub prev: Option<u32>,
    pub path: StatePath,
    pub name: String,
    /// RAFCON's class name.
    pub state_type: String,
    /// RAFCON's run id of the state activation (a call and its return share it).
    pub activation: u64,
    pub time: f64,
    #[serde(flatten)]
    pub kind: HistoryItemKind,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum HistoryItemKind {
    Start,
    Call {
        call_type: String,
        inputs: Values,
    },
    Return {
        call_type: String,
        outputs: Values,
        outcome: Option<OutcomeRef>,
    },
    /// `branches`: the first record of each branch.
    Concurrency {
        branches: Vec<HistoryBranch>,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct HistoryBranch {
    pub state_id: String,
    pub first: u32,
}

impl From<&rafcon_engine::Record> for HistoryItem {
    fn from(r: &rafcon_engine::Record) -> HistoryItem {
        use rafcon_engine::RecordKind;
        let kind = match &r.kind {
            RecordKind::Start => HistoryItemKind::Start,
            RecordKind::Call(ct) => HistoryItemKind::Call {
                call_type: ct.name().to_string(),
                inputs: values(r.data.named_inputs(&r.state)),
            },
            RecordKind::Return(ct, _) => HistoryItemKind::Return {
                call_type: ct.name().to_string(),
                outputs: values(r.data.named_outputs(&r.state)),
                outcome: r.outcome().as_ref().map(OutcomeRef::from),
            },
            RecordKind::Concurrency(branches) => HistoryItemKind::Concurrency {
                branches: branches
                    .iter()
                    .map(|(s, first)| HistoryBranch { state_id: s.as_str().to_string(), first: first.0 })
                    .collect(),
            },
        };
        HistoryItem {
            id: r.id.0,
            prev: r.prev.map(|p| p.0),
            path: (*r.path).clone(),
            name: r.state.name.clone(),
            state_type: r.state.state_type().class_name().to_string(),
            activation: r.activation,
            time: r.time,
            kind,
        }
    }
}
