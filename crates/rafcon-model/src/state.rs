//! States and their elements (spec 1.2–1.8): outcomes, data ports, scoped variables, transitions, data flows.

use crate::fxhash::FxBuildHasher;
use crate::id_map::IdMap;
use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, TransitionId};
use crate::value::{DataType, Value};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct Outcome {
    pub id: OutcomeId,
    pub name: String,
}

/// An input or output data port, or a scoped variable (same fields).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct DataPort {
    pub id: DataPortId,
    pub name: String,
    pub data_type: DataType,
    pub default_value: Value,
}

/// A transition inside a container. The start transition has `from_state` and `from_outcome` both null.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct Transition {
    pub id: TransitionId,
    pub from_state: Option<StateId>,
    pub from_outcome: Option<OutcomeId>,
    /// A child id, or the container's own id together with `to_outcome`. Null only in broken files.
    pub to_state: Option<StateId>,
    pub to_outcome: Option<OutcomeId>,
}

impl Transition {
    pub fn is_start(&self) -> bool {
        self.from_state.is_none() && self.from_outcome.is_none()
    }
}

/// A data flow inside a container, from a port (`from_state`, `from_key`) to a port (`to_state`, `to_key`);
/// the container itself is named by its own id.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct DataFlow {
    pub id: DataFlowId,
    pub from_state: StateId,
    pub from_key: DataPortId,
    pub to_state: StateId,
    pub to_key: DataPortId,
}

/// Which group of ports a port belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub enum PortKind {
    Input,
    Output,
    Scoped,
}

impl PortKind {
    pub fn label(self) -> &'static str {
        match self {
            PortKind::Input => "input data port",
            PortKind::Output => "output data port",
            PortKind::Scoped => "scoped variable",
        }
    }
}

/// The state types of spec 1.5. Numbers are those of RAFCON's monitoring wire format (spec 5.14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub enum StateType {
    Execution,
    Hierarchy,
    BarrierConcurrency,
    PreemptiveConcurrency,
    Library,
    Decider,
}

impl StateType {
    pub const ALL: [StateType; 6] = [
        StateType::Execution,
        StateType::Hierarchy,
        StateType::BarrierConcurrency,
        StateType::PreemptiveConcurrency,
        StateType::Library,
        StateType::Decider,
    ];

    /// RAFCON's Python class name.
    pub fn class_name(self) -> &'static str {
        match self {
            StateType::Execution => "ExecutionState",
            StateType::Hierarchy => "HierarchyState",
            StateType::BarrierConcurrency => "BarrierConcurrencyState",
            StateType::PreemptiveConcurrency => "PreemptiveConcurrencyState",
            StateType::Library => "LibraryState",
            StateType::Decider => "DeciderState",
        }
    }

    /// The `__jsonqualname__` RAFCON 2.4 writes.
    pub fn qualname(self) -> &'static str {
        match self {
            StateType::Execution => "rafcon.core.states.execution_state.ExecutionState",
            StateType::Hierarchy => "rafcon.core.states.hierarchy_state.HierarchyState",
            StateType::BarrierConcurrency => "rafcon.core.states.barrier_concurrency_state.BarrierConcurrencyState",
            StateType::PreemptiveConcurrency => {
                "rafcon.core.states.preemptive_concurrency_state.PreemptiveConcurrencyState"
            }
            StateType::Library => "rafcon.core.states.library_state.LibraryState",
            StateType::Decider => "rafcon.core.states.barrier_concurrency_state.DeciderState",
        }
    }

    /// Wire number of spec 5.14.
    pub fn number(self) -> u8 {
        match self {
            StateType::Execution => 1,
            StateType::Hierarchy => 2,
            StateType::BarrierConcurrency => 3,
            StateType::PreemptiveConcurrency => 4,
            StateType::Library => 5,
            StateType::Decider => 6,
        }
    }

    pub fn is_container(self) -> bool {
        matches!(self, StateType::Hierarchy | StateType::BarrierConcurrency | StateType::PreemptiveConcurrency)
    }

    pub fn is_concurrency(self) -> bool {
        matches!(self, StateType::BarrierConcurrency | StateType::PreemptiveConcurrency)
    }

    pub fn has_script(self) -> bool {
        matches!(self, StateType::Execution | StateType::Decider)
    }

    /// Parses a class name or a snake_case name (`HierarchyState`, `hierarchy`, `barrier_concurrency`).
    pub fn parse(s: &str) -> Option<StateType> {
        let norm = s.trim().to_ascii_lowercase().replace(['_', ' ', '-'], "");
        Some(match norm.as_str() {
            "execution" | "executionstate" => StateType::Execution,
            "hierarchy" | "hierarchystate" => StateType::Hierarchy,
            "barrier" | "barrierconcurrency" | "barrierconcurrencystate" => StateType::BarrierConcurrency,
            "preemptive" | "preemptiveconcurrency" | "preemptiveconcurrencystate" => StateType::PreemptiveConcurrency,
            "library" | "librarystate" => StateType::Library,
            "decider" | "deciderstate" => StateType::Decider,
            _ => return None,
        })
    }
}

/// The children and connections of a hierarchy, preemptive or barrier concurrency state.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
// One file for the three, which name each other.
#[cfg_attr(feature = "ts", ts(export_to = "State.ts"))]
pub struct Container {
    /// Children in insertion (for loaded machines: directory-listing) order. Shared, so that a snapshot of
    /// the machine costs nothing and an edit copies only the states on its path.
    #[cfg_attr(feature = "ts", ts(as = "std::collections::HashMap<String, State>"))]
    pub states: IndexMap<StateId, Arc<State>, FxBuildHasher>,
    #[cfg_attr(feature = "ts", ts(as = "std::collections::HashMap<String, Transition>"))]
    pub transitions: BTreeMap<TransitionId, Transition>,
    #[cfg_attr(feature = "ts", ts(as = "std::collections::HashMap<String, DataFlow>"))]
    pub data_flows: BTreeMap<DataFlowId, DataFlow>,
    pub scoped_variables: IdMap<DataPortId, DataPort>,
}

impl Container {
    /// The start transition: `from_state` and `from_outcome` both null.
    pub fn start_transition(&self) -> Option<&Transition> {
        self.transitions.values().find(|t| t.is_start())
    }

    /// The transition leaving `state` through `outcome`, if any.
    pub fn transition_from(&self, state: &StateId, outcome: OutcomeId) -> Option<&Transition> {
        self.transitions.values().find(|t| t.from_state.as_ref() == Some(state) && t.from_outcome == Some(outcome))
    }

    /// A new transition id: one above the highest in use (RAFCON draws from an increasing counter, so ids of
    /// removed transitions, whose layout may linger in `meta_data.json`, are not reused right away).
    /// Lets transitions and data flows share the id allocations of the states they name (`own`: the
    /// container's id): less memory, and id comparisons that stop at the pointer.
    pub fn share_ids(&mut self, own: &StateId) {
        let states = &self.states;
        let shared = |id: &mut StateId| {
            if id == own {
                *id = own.clone();
            } else if let Some((k, _)) = states.get_key_value(id) {
                *id = k.clone();
            }
        };
        for t in self.transitions.values_mut() {
            t.from_state.iter_mut().chain(t.to_state.iter_mut()).for_each(shared);
        }
        for f in self.data_flows.values_mut() {
            shared(&mut f.from_state);
            shared(&mut f.to_state);
        }
    }

    pub fn new_transition_id(&self) -> TransitionId {
        TransitionId(self.transitions.keys().next_back().map_or(1, |k| k.0.max(0) + 1))
    }

    /// A new data flow id: one above the highest in use.
    pub fn new_data_flow_id(&self) -> DataFlowId {
        DataFlowId(self.data_flows.keys().next_back().map_or(1, |k| k.0.max(0) + 1))
    }
}

/// A library state's reference to a library and its runtime-value overrides (spec 1.5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct LibraryState {
    /// `<root key>[/<category>/…]`, e.g. `generic` or `unit_test_state_machines/faulty_libraries`.
    pub library_path: String,
    /// The library's folder name, e.g. `wait`.
    pub library_name: String,
    /// The library machine's version at insertion time (a string in files; `None` for null).
    pub version: Option<String>,
    pub input_data_port_runtime_values: IdMap<DataPortId, Value>,
    pub use_runtime_value_input_data_ports: IdMap<DataPortId, bool>,
    pub output_data_port_runtime_values: IdMap<DataPortId, Value>,
    pub use_runtime_value_output_data_ports: IdMap<DataPortId, bool>,
    /// The library's root state, shared by every use of the library. `None` when the library was not found;
    /// the reference is kept so that saving loses nothing.
    #[serde(skip)]
    pub content: Option<Arc<State>>,
}

impl LibraryState {
    pub fn new(library_path: impl Into<String>, library_name: impl Into<String>) -> LibraryState {
        LibraryState {
            library_path: library_path.into(),
            library_name: library_name.into(),
            version: None,
            input_data_port_runtime_values: IdMap::new(),
            use_runtime_value_input_data_ports: IdMap::new(),
            output_data_port_runtime_values: IdMap::new(),
            use_runtime_value_output_data_ports: IdMap::new(),
            content: None,
        }
    }

    /// `library_path/library_name`, how users name a library.
    pub fn reference(&self) -> String {
        format!("{}/{}", self.library_path, self.library_name)
    }

    /// The value an input of the library state starts from: the runtime value if its flag is set,
    /// else the library port's own default.
    pub fn effective_input_default<'a>(&'a self, port: &'a DataPort) -> &'a Value {
        effective(&self.input_data_port_runtime_values, &self.use_runtime_value_input_data_ports, port)
    }

    /// The initial value of an output of the library state (same rule as inputs).
    pub fn effective_output_default<'a>(&'a self, port: &'a DataPort) -> &'a Value {
        effective(&self.output_data_port_runtime_values, &self.use_runtime_value_output_data_ports, port)
    }
}

fn effective<'a>(
    values: &'a IdMap<DataPortId, Value>,
    flags: &IdMap<DataPortId, bool>,
    port: &'a DataPort,
) -> &'a Value {
    if flags.get(&port.id).copied().unwrap_or(true)
        && let Some(v) = values.get(&port.id)
    {
        return v;
    }
    &port.default_value
}

/// The part of a state that depends on its type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
// One file for the three, which name each other.
#[cfg_attr(feature = "ts", ts(export_to = "State.ts"))]
pub enum StateKind {
    /// A leaf running its `script.py` (`None`: the file is missing; the state aborts when run).
    Execution {
        script: Option<Arc<str>>,
    },
    /// The decider child of a barrier concurrency state; a leaf with a script.
    Decider {
        script: Option<Arc<str>>,
    },
    Hierarchy(Container),
    PreemptiveConcurrency(Container),
    BarrierConcurrency(Container),
    Library(Box<LibraryState>),
}

/// A state of any type (spec 1.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
// One file for the three, which name each other.
#[cfg_attr(feature = "ts", ts(export_to = "State.ts"))]
pub struct State {
    pub id: StateId,
    pub name: String,
    pub description: Option<String>,
    pub outcomes: IdMap<OutcomeId, Outcome>,
    pub input_data_ports: IdMap<DataPortId, DataPort>,
    pub output_data_ports: IdMap<DataPortId, DataPort>,
    /// `semantic_data.json`: a string-keyed map, `{}` when absent.
    pub semantic_data: Value,
    /// `meta_data.json` (GUI layout of the state and its elements), kept verbatim; `None` when the state has
    /// no such file.
    #[serde(deserialize_with = "crate::value::deserialize_meta")]
    pub meta: Value,
    pub kind: StateKind,
}

/// The default script of a new execution state.
pub const DEFAULT_SCRIPT: &str =
    "\ndef execute(self, inputs, outputs, gvm):\n    self.logger.debug(\"Hello world\")\n    return \"success\"\n";

/// `{0: success, -1: aborted, -2: preempted}`.
pub fn default_outcomes() -> IdMap<OutcomeId, Outcome> {
    let mut m = reserved_outcomes();
    m.insert(OutcomeId::SUCCESS, Outcome { id: OutcomeId::SUCCESS, name: "success".into() });
    m
}

/// Only `-1 aborted` and `-2 preempted`.
pub fn reserved_outcomes() -> IdMap<OutcomeId, Outcome> {
    let mut m = IdMap::new();
    m.insert(OutcomeId::ABORTED, Outcome { id: OutcomeId::ABORTED, name: "aborted".into() });
    m.insert(OutcomeId::PREEMPTED, Outcome { id: OutcomeId::PREEMPTED, name: "preempted".into() });
    m
}

/// The smallest integer ≥ `start` not in `used`.
pub(crate) fn smallest_free(used: impl Iterator<Item = i64>, start: i64) -> i64 {
    let mut v: Vec<i64> = used.filter(|&i| i >= start).collect();
    v.sort_unstable();
    let mut candidate = start;
    for i in v {
        if i == candidate {
            candidate += 1;
        } else if i > candidate {
            break;
        }
    }
    candidate
}

impl State {
    /// A new state of the given type with a random id, RAFCON's default outcomes and, for execution states,
    /// the default script; a barrier state gets its decider.
    pub fn new(state_type: StateType, name: impl Into<String>) -> State {
        let kind = match state_type {
            StateType::Execution => StateKind::Execution { script: Some(Arc::from(DEFAULT_SCRIPT)) },
            StateType::Decider => StateKind::Decider { script: Some(Arc::from(DEFAULT_SCRIPT)) },
            StateType::Hierarchy => StateKind::Hierarchy(Container::default()),
            StateType::PreemptiveConcurrency => StateKind::PreemptiveConcurrency(Container::default()),
            StateType::BarrierConcurrency => {
                let mut c = Container::default();
                let decider = State::new_decider();
                c.states.insert(decider.id.clone(), Arc::new(decider));
                StateKind::BarrierConcurrency(c)
            }
            StateType::Library => StateKind::Library(Box::new(LibraryState::new("", ""))),
        };
        let id = if state_type == StateType::Decider { StateId::decider() } else { StateId::random() };
        State {
            id,
            name: name.into(),
            description: None,
            outcomes: default_outcomes(),
            input_data_ports: IdMap::new(),
            output_data_ports: IdMap::new(),
            semantic_data: Value::empty_dict(),
            meta: Value::None,
            kind,
        }
    }

    /// A barrier's decider: id `unique_decider_state_id`, name `Decider`.
    pub fn new_decider() -> State {
        let mut d = State::new(StateType::Decider, "Decider");
        d.id = StateId::decider();
        d
    }

    pub fn state_type(&self) -> StateType {
        match &self.kind {
            StateKind::Execution { .. } => StateType::Execution,
            StateKind::Decider { .. } => StateType::Decider,
            StateKind::Hierarchy(_) => StateType::Hierarchy,
            StateKind::PreemptiveConcurrency(_) => StateType::PreemptiveConcurrency,
            StateKind::BarrierConcurrency(_) => StateType::BarrierConcurrency,
            StateKind::Library(_) => StateType::Library,
        }
    }

    pub fn container(&self) -> Option<&Container> {
        match &self.kind {
            StateKind::Hierarchy(c) | StateKind::PreemptiveConcurrency(c) | StateKind::BarrierConcurrency(c) => Some(c),
            _ => None,
        }
    }

    pub fn container_mut(&mut self) -> Option<&mut Container> {
        match &mut self.kind {
            StateKind::Hierarchy(c) | StateKind::PreemptiveConcurrency(c) | StateKind::BarrierConcurrency(c) => Some(c),
            _ => None,
        }
    }

    pub fn library(&self) -> Option<&LibraryState> {
        match &self.kind {
            StateKind::Library(l) => Some(l),
            _ => None,
        }
    }

    pub fn library_mut(&mut self) -> Option<&mut LibraryState> {
        match &mut self.kind {
            StateKind::Library(l) => Some(l),
            _ => None,
        }
    }

    /// The script source of an execution or decider state.
    pub fn script(&self) -> Option<&Arc<str>> {
        match &self.kind {
            StateKind::Execution { script } | StateKind::Decider { script } => script.as_ref(),
            _ => None,
        }
    }

    /// Children of a container (none for other states).
    pub fn children(&self) -> impl Iterator<Item = &Arc<State>> {
        self.container().into_iter().flat_map(|c| c.states.values())
    }

    pub fn child(&self, id: &StateId) -> Option<&Arc<State>> {
        self.container().and_then(|c| c.states.get(id))
    }

    pub fn scoped_variables(&self) -> Option<&IdMap<DataPortId, DataPort>> {
        self.container().map(|c| &c.scoped_variables)
    }

    pub fn ports(&self, kind: PortKind) -> Option<&IdMap<DataPortId, DataPort>> {
        match kind {
            PortKind::Input => Some(&self.input_data_ports),
            PortKind::Output => Some(&self.output_data_ports),
            PortKind::Scoped => self.scoped_variables(),
        }
    }

    pub fn ports_mut(&mut self, kind: PortKind) -> Option<&mut IdMap<DataPortId, DataPort>> {
        match kind {
            PortKind::Input => Some(&mut self.input_data_ports),
            PortKind::Output => Some(&mut self.output_data_ports),
            PortKind::Scoped => self.container_mut().map(|c| &mut c.scoped_variables),
        }
    }

    /// Finds a port of any group by id (inputs, outputs, scoped variables).
    pub fn port(&self, id: DataPortId) -> Option<(PortKind, &DataPort)> {
        for kind in [PortKind::Input, PortKind::Output, PortKind::Scoped] {
            if let Some(p) = self.ports(kind).and_then(|m| m.get(&id)) {
                return Some((kind, p));
            }
        }
        None
    }

    pub fn outcome_by_name(&self, name: &str) -> Option<&Outcome> {
        self.outcomes.values().find(|o| o.name == name)
    }

    /// New outcome id: the smallest non-negative integer not yet used.
    pub fn new_outcome_id(&self) -> OutcomeId {
        OutcomeId(smallest_free(self.outcomes.keys().map(|k| k.0), 0))
    }

    /// New port id: the smallest non-negative integer not used by any input, output or scoped variable.
    pub fn new_port_id(&self) -> DataPortId {
        let ids = self
            .input_data_ports
            .keys()
            .chain(self.output_data_ports.keys())
            .chain(self.scoped_variables().into_iter().flat_map(|m| m.keys()))
            .map(|k| k.0);
        DataPortId(smallest_free(ids, 0))
    }

    /// Number of states in this subtree (library contents not counted, the library state itself is).
    pub fn count_states(&self) -> usize {
        1 + self.children().map(|c| c.count_states()).sum::<usize>()
    }

    /// The description shown for the state: a library state shows its library's.
    pub fn effective_description(&self) -> Option<&str> {
        match &self.kind {
            StateKind::Library(l) => l.content.as_ref().and_then(|c| c.description.as_deref()),
            _ => self.description.as_deref(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_states_get_rafcons_default_outcomes() {
        let s = State::new(StateType::Execution, "A");
        let names: Vec<_> = s.outcomes.values().map(|o| (o.id.0, o.name.as_str())).collect();
        assert_eq!(names, [(-2, "preempted"), (-1, "aborted"), (0, "success")]);
        assert_eq!(s.new_outcome_id(), OutcomeId(1));
        assert_eq!(s.new_port_id(), DataPortId(0));
    }

    #[test]
    fn a_new_barrier_state_has_its_decider() {
        let b = State::new(StateType::BarrierConcurrency, "B");
        let c = b.container().unwrap();
        let d = c.states.get(&StateId::decider()).unwrap();
        assert_eq!(d.state_type(), StateType::Decider);
        assert_eq!(d.name, "Decider");
    }

    #[test]
    fn smallest_free_id_fills_gaps() {
        assert_eq!(smallest_free([0, 1, 3].into_iter(), 0), 2);
        assert_eq!(smallest_free([-2, -1].into_iter(), 0), 0);
        assert_eq!(smallest_free([1, 2].into_iter(), 1), 3);
    }

    #[test]
    fn library_runtime_values_apply_only_with_their_flag() {
        let port = DataPort {
            id: DataPortId(0),
            name: "t".into(),
            data_type: DataType::new("float"),
            default_value: Value::Float(1.0),
        };
        let mut l = LibraryState::new("generic", "wait");
        l.input_data_port_runtime_values.insert(DataPortId(0), Value::Float(2.0));
        l.use_runtime_value_input_data_ports.insert(DataPortId(0), true);
        assert_eq!(l.effective_input_default(&port), &Value::Float(2.0));
        l.use_runtime_value_input_data_ports.insert(DataPortId(0), false);
        assert_eq!(l.effective_input_default(&port), &Value::Float(1.0));
    }
}
