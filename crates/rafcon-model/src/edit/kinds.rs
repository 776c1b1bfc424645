//! The closed set of [`Edit`]s, what applying one answers ([`Applied`]), why one is refused ([`EditError`]),
//! and RAFCON's id counters the connection-making edits draw from ([`IdCounters`]).

use crate::diagnostic::Diagnostic;
use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
use crate::machine::PathError;
use crate::state::{PortKind, State, StateType};
use crate::value::{DataType, Value};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One change to a state machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub enum Edit {
    /// Adds a child to the container at `parent`, at `index` in child order (default: last). A clashing id
    /// is replaced by a new random one (RAFCON compat, spec 3.1). In a barrier state, each non-negative
    /// outcome of the new child gets a transition to the decider.
    AddState {
        parent: StatePath,
        state: Box<State>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        index: Option<usize>,
    },
    /// Removes a state with every transition and data flow of its parent that refers to it.
    RemoveState {
        path: StatePath,
    },
    /// Replaces a state (and its subtree) as a whole; the inverse of every edit.
    ReplaceState {
        path: StatePath,
        state: Arc<State>,
    },
    SetName {
        path: StatePath,
        name: String,
    },
    SetDescription {
        path: StatePath,
        description: Option<String>,
    },
    /// The `script.py` source of an execution or decider state.
    SetScript {
        path: StatePath,
        script: Option<String>,
    },
    SetSemanticData {
        path: StatePath,
        data: Value,
    },
    /// The state's `meta_data.json` content (GUI layout), replaced as a whole.
    SetMeta {
        path: StatePath,
        #[serde(deserialize_with = "crate::value::deserialize_meta")]
        meta: Value,
    },
    /// `sm_meta_data.json` of the machine.
    SetMachineMeta {
        #[serde(deserialize_with = "crate::value::deserialize_meta")]
        meta: Value,
    },
    AddOutcome {
        path: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<OutcomeId>,
        name: String,
    },
    /// Removes an outcome, the parent's transition leaving through it and (containers) the internal
    /// transitions ending in it.
    RemoveOutcome {
        path: StatePath,
        id: OutcomeId,
    },
    RenameOutcome {
        path: StatePath,
        id: OutcomeId,
        name: String,
    },
    AddPort {
        path: StatePath,
        kind: PortKind,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<DataPortId>,
        name: String,
        data_type: DataType,
        #[serde(default)]
        default_value: Value,
    },
    /// Removes a port or scoped variable and every data flow using it.
    RemovePort {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
    },
    RenamePort {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        name: String,
    },
    /// Changes a port's type; the default is kept if it still fits, converted between int and float, or
    /// reset to `None` (RAFCON compat), unless a new default is given. `keep_default`: the default stays
    /// as it is even if it no longer fits (RAFCON compat: spec 4.3, the `data_type` setter; `default_value`
    /// is then ignored).
    SetPortType {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        data_type: DataType,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        default_value: Option<Value>,
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        keep_default: bool,
    },
    /// Sets a default value; a string is converted to the port type as RAFCON does (spec 1.4).
    SetPortDefault {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        default_value: Value,
    },
    AddTransition {
        container: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<TransitionId>,
        from_state: Option<StateId>,
        from_outcome: Option<OutcomeId>,
        to_state: StateId,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        to_outcome: Option<OutcomeId>,
    },
    RemoveTransition {
        container: StatePath,
        id: TransitionId,
    },
    /// Rewires an existing transition (all four ends are given).
    ModifyTransition {
        container: StatePath,
        id: TransitionId,
        from_state: Option<StateId>,
        from_outcome: Option<OutcomeId>,
        to_state: StateId,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        to_outcome: Option<OutcomeId>,
    },
    AddDataFlow {
        container: StatePath,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        id: Option<DataFlowId>,
        from_state: StateId,
        from_key: DataPortId,
        to_state: StateId,
        to_key: DataPortId,
    },
    RemoveDataFlow {
        container: StatePath,
        id: DataFlowId,
    },
    ModifyDataFlow {
        container: StatePath,
        id: DataFlowId,
        from_state: StateId,
        from_key: DataPortId,
        to_state: StateId,
        to_key: DataPortId,
    },
    /// Changes a state's type, keeping id, name, outcomes, ports and whatever children and connections the
    /// new type can hold.
    ChangeStateType {
        path: StatePath,
        state_type: StateType,
    },
    /// Moves children (and scoped variables) of a container into a new hierarchy state, reconnecting
    /// everything that crossed the new boundary through new outcomes and ports, as RAFCON's
    /// `group_states` does. New transition ids are drawn from `counters` (RAFCON's process-wide counters;
    /// without them from the highest ids in use); the normalised edit says where they stand after.
    Group {
        container: StatePath,
        states: Vec<StateId>,
        #[serde(default)]
        scoped_variables: Vec<DataPortId>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        new_state_id: Option<StateId>,
        #[serde(default)]
        #[cfg_attr(feature = "ts", ts(optional = nullable))]
        name: Option<String>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "ts", ts(optional))]
        counters: Option<IdCounters>,
        /// Output only: the counters after the edit (ignored when applied).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "ts", ts(optional))]
        counters_after: Option<IdCounters>,
    },
    /// Dissolves a container state into its parent, connecting its children to what it was connected to,
    /// as RAFCON's `ungroup_state` does (new transition and data flow ids drawn from `counters`).
    Ungroup {
        path: StatePath,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "ts", ts(optional))]
        counters: Option<IdCounters>,
        /// Output only: the counters after the edit (ignored when applied).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "ts", ts(optional))]
        counters_after: Option<IdCounters>,
    },
    /// A library state's runtime value of an input or output port and its use flag.
    SetRuntimeValue {
        path: StatePath,
        kind: PortKind,
        id: DataPortId,
        value: Value,
        use_runtime_value: bool,
    },
    /// Several edits applied as one (all or nothing).
    Batch {
        edits: Vec<Edit>,
    },
}

/// The result of an applied edit.
#[derive(Clone, Debug, PartialEq)]
pub struct Applied {
    /// The edit as applied, with every id it assigned filled in.
    pub edit: Edit,
    /// Undoes the edit exactly.
    pub inverse: Edit,
    /// The state whose subtree changed (`None`: only the machine header changed).
    pub scope: Option<StatePath>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    #[error(transparent)]
    Path(#[from] PathError),
    #[error("{0}")]
    Refused(String),
    #[error("{}", .0.first().map(|d| d.message.clone()).unwrap_or_default())]
    Violates(Vec<Diagnostic>),
}

/// RAFCON's process-wide counters of transition and data flow ids (`rafcon.core.id_generator`): the last
/// id each handed out. Edits that make connections as RAFCON's API does draw the next ones from them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct IdCounters {
    pub transition: u64,
    pub data_flow: u64,
}

impl Edit {
    /// A short human description, for the modification history, with state paths as ids.
    pub fn describe(&self) -> String {
        self.describe_with(&|p| p.to_string())
    }

    /// A short human description naming each state path as `state` writes it (e.g. as a path of names).
    pub fn describe_with(&self, state: &dyn Fn(&StatePath) -> String) -> String {
        let s = state;
        match self {
            Edit::AddState { parent, state, .. } => {
                format!("add {} {:?} to {}", state.state_type().class_name(), state.name, s(parent))
            }
            Edit::RemoveState { path } => format!("remove state {}", s(path)),
            Edit::ReplaceState { path, .. } => format!("restore state {}", s(path)),
            Edit::SetName { path, name } => format!("rename {} to {name:?}", s(path)),
            Edit::SetDescription { path, .. } => format!("change description of {}", s(path)),
            Edit::SetScript { path, .. } => format!("change script of {}", s(path)),
            Edit::SetSemanticData { path, .. } => format!("change semantic data of {}", s(path)),
            Edit::SetMeta { path, .. } => format!("change layout of {}", s(path)),
            Edit::SetMachineMeta { .. } => "change state machine meta data".into(),
            Edit::AddOutcome { path, name, .. } => format!("add outcome {name:?} to {}", s(path)),
            Edit::RemoveOutcome { path, id } => format!("remove outcome {id} of {}", s(path)),
            Edit::RenameOutcome { path, id, name } => format!("rename outcome {id} of {} to {name:?}", s(path)),
            Edit::AddPort { path, kind, name, .. } => format!("add {} {name:?} to {}", kind.label(), s(path)),
            Edit::RemovePort { path, kind, id } => format!("remove {} {id} of {}", kind.label(), s(path)),
            Edit::RenamePort { path, kind, id, name } => {
                format!("rename {} {id} of {} to {name:?}", kind.label(), s(path))
            }
            Edit::SetPortType { path, kind, id, data_type, .. } => {
                format!("set type of {} {id} of {} to {data_type}", kind.label(), s(path))
            }
            Edit::SetPortDefault { path, kind, id, .. } => {
                format!("set default of {} {id} of {}", kind.label(), s(path))
            }
            Edit::AddTransition { container, .. } => format!("add transition in {}", s(container)),
            Edit::RemoveTransition { container, id } => format!("remove transition {id} in {}", s(container)),
            Edit::ModifyTransition { container, id, .. } => format!("change transition {id} in {}", s(container)),
            Edit::AddDataFlow { container, .. } => format!("add data flow in {}", s(container)),
            Edit::RemoveDataFlow { container, id } => format!("remove data flow {id} in {}", s(container)),
            Edit::ModifyDataFlow { container, id, .. } => format!("change data flow {id} in {}", s(container)),
            Edit::ChangeStateType { path, state_type } => format!("change {} to {}", s(path), state_type.class_name()),
            Edit::Group { container, states, .. } => format!("group {} states in {}", states.len(), s(container)),
            Edit::Ungroup { path, .. } => format!("ungroup {}", s(path)),
            Edit::SetRuntimeValue { path, id, .. } => format!("set runtime value of port {id} of {}", s(path)),
            Edit::Batch { edits } => match edits.len() {
                1 => edits[0].describe_with(s),
                n => format!("{n} changes"),
            },
        }
    }
}
