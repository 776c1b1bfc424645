//! RAFCON's state machine model: states, outcomes, data ports, transitions, data flows and scoped variables;
//! the validity rules of spec section 3; and the closed set of [`Edit`]s through which every change goes.
//!
//! Architecture Invariant: no IO, no threads, no Python. Files are `rafcon-format`'s business, running is
//! `rafcon-engine`'s.

pub mod builder;
mod diagnostic;
pub mod edit;
pub mod fxhash;
mod id_map;
mod ids;
mod lint;
pub mod lookup;
mod machine;
pub mod rules;
mod state;
#[cfg(feature = "ts")]
mod ts;
pub mod value;

pub use diagnostic::{Diagnostic, Element, Severity};
pub use edit::{Applied, Edit, EditError, EditHistory, IdCounters, apply, apply_unchecked};
pub use id_map::IdMap;
pub use ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
pub use lint::{check_machine, script_defines_execute};
pub use lookup::{LookupError, StateLookup};
pub use machine::{PathError, RAFCON_FORMAT_VERSION, StateMachine};
pub use state::{
    Container, DEFAULT_SCRIPT, DataFlow, DataPort, LibraryState, Outcome, PortKind, State, StateKind, StateType,
    Transition, default_outcomes, reserved_outcomes,
};
pub use value::{DataType, Dict, Json, Key, ObjectValue, Opaque, OpaqueObject, Value};
