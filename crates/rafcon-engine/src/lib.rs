//! The execution engine: runs a RAFCON state machine with RAFCON's semantics (spec section 5) —
//! hierarchy, preemptive and barrier concurrency, library states, data flows, scoped and global variables,
//! errors and preemption — and reports what happens as events and an in-memory history.
//!
//! Architecture Invariant: knows nothing about Python, async runtimes, sockets or JSON. Behaviours of
//! execution states come through the [`ScriptHost`] trait; observers read events from a bus that never
//! blocks the engine.
//!
//! Architecture Invariant: no thread per state. Hierarchy children run on their parent's thread; each
//! branch of a concurrency state gets one OS thread, joined before the concurrency state finishes.

mod activation;
mod bus;
mod context;
mod control;
mod dialog;
mod engine;
mod events;
mod gvm;
mod history;
mod host;
mod index;
mod pool;
mod ports;
mod replay;
mod run;
mod scoped;
mod status;

pub use activation::Interrupt;
pub use bus::{Bus, Lagged, PacedReceiver, Sequenced, Subscription};
pub use context::{BranchResult, DeciderInfo, MachineControl, OUTPUT_BACKLOG, ScriptContext, StateRef};
pub use control::{Breakpoint, Hold};
pub use dialog::{DialogAnswer, DialogReply, DialogRequest, Dialogs};
pub use engine::{
    ActiveState, ControlError, EditHandler, Engine, EngineConfig, LibraryResolver, LiveEditError, Replay, RunResult,
    StartMode, StartOptions, Step,
};
pub use events::{Event, EventBus, EventKind, RunId};
pub use gvm::{GlobalVariableManager, GvmChange, GvmChangeKind, GvmError, SetOptions, gvm_type_accepts};
pub use history::{History, Record, RecordConsumer, RecordId, RecordKind};
pub use host::{
    Behaviour, NATIVE_MARKER, NativeHost, ScriptCall, ScriptError, ScriptHost, ScriptOutcome, native_marker,
};
pub use ports::PortValues;
pub use replay::{ReplayError, ReplayItem, ReplayKind, replay_point};
pub use run::outcome_for_value;
pub use scoped::{ScopedChange, ScopedData, ScopedEntry, ScopedKey};
pub use status::{CallType, EngineMode, LogLevel, StateStatus};
