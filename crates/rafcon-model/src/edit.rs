//! Edits: the only way to change a machine.
//!
//! Every edit is applied to the state at its *scope* (the smallest state whose subtree it changes), then the
//! scope is re-checked against the rules of spec section 3. An edit that introduces a violation is undone
//! and rejected with the reason; the model is then exactly as before. An applied edit answers with its
//! normalised form (ids it assigned filled in, so that re-applying it is deterministic) and its inverse: a
//! [`Edit::ReplaceState`] holding the scope as it was. Because the machine's states are shared (`Arc`), that
//! snapshot costs one reference count.
//!
//! `kinds.rs` is the closed set of edits; `apply.rs` applies one (`apply`), handing it to `states.rs`,
//! `elements.rs`, `connections.rs` or `group.rs` by its kind; `access.rs` holds what they share;
//! `history.rs` is undo and redo.

mod access;
mod apply;
mod connections;
mod elements;
mod group;
mod history;
mod kinds;
mod states;

pub use access::normalize_start;
pub use apply::{apply, apply_unchecked};
pub use history::EditHistory;
pub use kinds::{Applied, Edit, EditError, IdCounters};
pub use states::library_state;
