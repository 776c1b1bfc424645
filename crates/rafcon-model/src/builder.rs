//! An API for programmatic state machine generation. Every call is an [`Edit`], so a generated machine
//! obeys the same rules as one edited in the GUI; mistakes come back as [`EditError`]s.
//!
//! ```
//! use rafcon_model::builder::Builder;
//! use rafcon_model::{StateType, Value, check_machine};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut b = Builder::new(StateType::Hierarchy, "counter demo");
//! let root = b.root();
//! let limit = b.input(&root, "limit", "int", Value::Int(3))?;
//! let result = b.output(&root, "result", "int", Value::None)?;
//! let counter = b.scoped_variable(&root, "counter", "int", Value::Int(0))?;
//!
//! let inc = b.state(&root, StateType::Execution, "Increment")?;
//! b.script(&inc, "def execute(self, inputs, outputs, gvm):\n    outputs['value'] = inputs['value'] + 1\n    return 0\n")?;
//! let inc_in = b.input(&inc, "value", "int", Value::Int(0))?;
//! let inc_out = b.output(&inc, "value", "int", Value::Int(0))?;
//!
//! let check = b.state(&root, StateType::Execution, "Check")?;
//! b.script(&check, "def execute(self, inputs, outputs, gvm):\n    return 'done' if inputs['value'] >= inputs['limit'] else 'again'\n")?;
//! b.rename_outcome(&check, "success", "done")?;
//! b.outcome(&check, "again")?;
//! let check_value = b.input(&check, "value", "int", Value::Int(0))?;
//! let check_limit = b.input(&check, "limit", "int", Value::Int(3))?;
//!
//! b.start(&root, &inc)?;
//! b.transition(&inc, "success", &check)?;
//! b.transition(&check, "again", &inc)?;
//! b.exit(&check, "done", "success")?;
//! b.data_flow(&root, counter, &inc, inc_in)?;
//! b.data_flow(&inc, inc_out, &root, counter)?;
//! b.data_flow(&inc, inc_out, &check, check_value)?;
//! b.data_flow(&root, limit, &check, check_limit)?;
//! b.data_flow(&root, counter, &root, result)?;
//!
//! let sm = b.finish();
//! assert!(check_machine(&sm).iter().all(|d| !d.is_error()));
//!
//! // Save it in RAFCON's format.
//! let dir = std::env::temp_dir().join(format!("builder-doc-{}", std::process::id()));
//! rafcon_format::save(&sm, &dir)?;
//! assert!(dir.join("statemachine.json").is_file());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```

use crate::edit::{Edit, EditError, apply};
use crate::ids::{DataPortId, OutcomeId, StatePath};
use crate::machine::StateMachine;
use crate::state::{PortKind, State, StateType};
use crate::value::{DataType, Value};

/// Builds a state machine through edits.
pub struct Builder {
    sm: StateMachine,
}

impl Builder {
    /// A machine whose root is a new state of `root_type`.
    pub fn new(root_type: StateType, name: &str) -> Builder {
        Builder { sm: StateMachine::new(State::new(root_type, name)) }
    }

    /// Starts from an existing machine.
    pub fn from_machine(sm: StateMachine) -> Builder {
        Builder { sm }
    }

    pub fn root(&self) -> StatePath {
        self.sm.root_path()
    }

    pub fn machine(&self) -> &StateMachine {
        &self.sm
    }

    pub fn finish(self) -> StateMachine {
        self.sm
    }

    /// Applies any edit.
    pub fn edit(&mut self, edit: Edit) -> Result<Edit, EditError> {
        apply(&mut self.sm, edit).map(|a| a.edit)
    }

    /// Adds a new child state of the given type; returns its path.
    pub fn state(&mut self, parent: &StatePath, state_type: StateType, name: &str) -> Result<StatePath, EditError> {
        self.add(parent, State::new(state_type, name))
    }

    /// Adds a prepared state (e.g. one with a chosen id); returns its path.
    pub fn add(&mut self, parent: &StatePath, state: State) -> Result<StatePath, EditError> {
        match self.edit(Edit::AddState { parent: parent.clone(), state: Box::new(state), index: None })? {
            Edit::AddState { state, .. } => Ok(parent.child(&state.id)),
            _ => Err(EditError::Refused("unexpected normalisation of AddState".into())),
        }
    }

    pub fn script(&mut self, path: &StatePath, source: &str) -> Result<(), EditError> {
        self.edit(Edit::SetScript { path: path.clone(), script: Some(source.to_string()) }).map(|_| ())
    }

    pub fn description(&mut self, path: &StatePath, text: &str) -> Result<(), EditError> {
        self.edit(Edit::SetDescription { path: path.clone(), description: Some(text.to_string()) }).map(|_| ())
    }

    fn port(
        &mut self,
        path: &StatePath,
        kind: PortKind,
        name: &str,
        ty: &str,
        default: Value,
    ) -> Result<DataPortId, EditError> {
        let edit = Edit::AddPort {
            path: path.clone(),
            kind,
            id: None,
            name: name.into(),
            data_type: DataType::new(ty),
            default_value: default,
        };
        match self.edit(edit)? {
            Edit::AddPort { id: Some(id), .. } => Ok(id),
            _ => Err(EditError::Refused("unexpected normalisation of AddPort".into())),
        }
    }

    pub fn input(&mut self, path: &StatePath, name: &str, ty: &str, default: Value) -> Result<DataPortId, EditError> {
        self.port(path, PortKind::Input, name, ty, default)
    }

    pub fn output(&mut self, path: &StatePath, name: &str, ty: &str, default: Value) -> Result<DataPortId, EditError> {
        self.port(path, PortKind::Output, name, ty, default)
    }

    pub fn scoped_variable(
        &mut self,
        path: &StatePath,
        name: &str,
        ty: &str,
        default: Value,
    ) -> Result<DataPortId, EditError> {
        self.port(path, PortKind::Scoped, name, ty, default)
    }

    /// Adds an outcome; returns its id.
    pub fn outcome(&mut self, path: &StatePath, name: &str) -> Result<OutcomeId, EditError> {
        match self.edit(Edit::AddOutcome { path: path.clone(), id: None, name: name.into() })? {
            Edit::AddOutcome { id: Some(id), .. } => Ok(id),
            _ => Err(EditError::Refused("unexpected normalisation of AddOutcome".into())),
        }
    }

    pub fn rename_outcome(&mut self, path: &StatePath, old: &str, new: &str) -> Result<(), EditError> {
        let id = self.outcome_id(path, old)?;
        self.edit(Edit::RenameOutcome { path: path.clone(), id, name: new.into() }).map(|_| ())
    }

    /// The id of a state's outcome, by name.
    pub fn outcome_id(&self, path: &StatePath, name: &str) -> Result<OutcomeId, EditError> {
        let s = self.sm.state(path)?;
        s.outcome_by_name(name)
            .map(|o| o.id)
            .ok_or_else(|| EditError::Refused(format!("state {path} ({:?}) has no outcome {name:?}", s.name)))
    }

    /// Makes `child` the start state of `container`.
    pub fn start(&mut self, container: &StatePath, child: &StatePath) -> Result<(), EditError> {
        let to = child.last().cloned().ok_or(crate::PathError::Empty)?;
        self.edit(Edit::AddTransition {
            container: container.clone(),
            id: None,
            from_state: None,
            from_outcome: None,
            to_state: to,
            to_outcome: None,
        })
        .map(|_| ())
    }

    /// A transition from `from`'s outcome `outcome` to its sibling `to`.
    pub fn transition(&mut self, from: &StatePath, outcome: &str, to: &StatePath) -> Result<(), EditError> {
        let container = from.parent().ok_or_else(|| EditError::Refused("the root state has no siblings".into()))?;
        let o = self.outcome_id(from, outcome)?;
        let edit = Edit::AddTransition {
            container,
            id: None,
            from_state: from.last().cloned(),
            from_outcome: Some(o),
            to_state: to.last().cloned().ok_or(crate::PathError::Empty)?,
            to_outcome: None,
        };
        self.edit(edit).map(|_| ())
    }

    /// A transition from `from`'s outcome `outcome` to its parent's outcome `parent_outcome`.
    pub fn exit(&mut self, from: &StatePath, outcome: &str, parent_outcome: &str) -> Result<(), EditError> {
        let container = from.parent().ok_or_else(|| EditError::Refused("the root state has no parent".into()))?;
        let o = self.outcome_id(from, outcome)?;
        let po = self.outcome_id(&container, parent_outcome)?;
        let edit = Edit::AddTransition {
            container: container.clone(),
            id: None,
            from_state: from.last().cloned(),
            from_outcome: Some(o),
            to_state: container.last().cloned().ok_or(crate::PathError::Empty)?,
            to_outcome: Some(po),
        };
        self.edit(edit).map(|_| ())
    }

    /// A data flow between two ports; the container is found from the two states (siblings, or a container
    /// and its child, or a container with itself).
    pub fn data_flow(
        &mut self,
        from: &StatePath,
        from_key: DataPortId,
        to: &StatePath,
        to_key: DataPortId,
    ) -> Result<(), EditError> {
        let container = if from == to {
            from.clone()
        } else if from.parent().as_ref() == Some(to) {
            to.clone()
        } else if to.parent().as_ref() == Some(from) {
            from.clone()
        } else {
            from.parent().ok_or_else(|| EditError::Refused(format!("no container holds both {from} and {to}")))?
        };
        let edit = Edit::AddDataFlow {
            container,
            id: None,
            from_state: from.last().cloned().ok_or(crate::PathError::Empty)?,
            from_key,
            to_state: to.last().cloned().ok_or(crate::PathError::Empty)?,
            to_key,
        };
        self.edit(edit).map(|_| ())
    }
}
