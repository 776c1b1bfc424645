//! Problems: what `rafcon validate` finds in each open machine, in the snapshot and kept current while the
//! machine is edited — the model's checks are redone in the background after each change (a `problems`
//! event when the list changed), what the files showed at loading stays while its state is in the machine.

use rafcon_model::{Diagnostic, StateMachine, StatePath, StateType};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Edits in quick succession (a drag, a script's insertions) are checked once, this long after the first.
pub(crate) const SETTLE: Duration = Duration::from_millis(150);

/// A machine's problems as the view holds them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Problems {
    /// Found when the files were read and not by checking the model (a missing library, an unreadable file).
    pub of_files: Vec<Diagnostic>,
    /// Everything now: `of_files` for states still in the machine, and the checks of the model.
    pub now: Vec<Diagnostic>,
}

impl Problems {
    /// The problems of a machine as loaded: everything the load reported.
    pub fn of_load(loaded: &rafcon_format::Loaded) -> Problems {
        Problems { of_files: loaded.file_diagnostics().to_vec(), now: loaded.diagnostics.clone() }
    }

    /// The problems of a machine made in the editor.
    pub fn of_new(sm: &StateMachine) -> Problems {
        Problems { of_files: Vec::new(), now: rafcon_model::check_machine(sm) }
    }

    /// The same problems for the machine as it is now.
    pub(crate) fn recheck(&self, sm: &StateMachine, folders: &HashMap<StatePath, PathBuf>) -> Vec<Diagnostic> {
        let mut now: Vec<Diagnostic> = self
            .of_files
            .iter()
            .filter(|d| d.state_path.as_ref().is_none_or(|p| still_there(sm, p)))
            .cloned()
            .collect();
        now.extend(rafcon_format::checked(sm, folders));
        now
    }
}

/// Whether the state at `path` is still in the machine; a path into a library's contents counts as long as
/// the library state is there.
fn still_there(sm: &StateMachine, path: &StatePath) -> bool {
    let ids = &path.0;
    (1..=ids.len())
        .rev()
        .find_map(|n| sm.state(&StatePath(ids[..n].to_vec())).ok().map(|s| (n, s)))
        .is_some_and(|(n, s)| n == ids.len() || s.state_type() == StateType::Library)
}

/// Runs the checks of changed machines in the background, one at a time, so that a later check always sees
/// a later model than an earlier one.
pub struct Checker {
    pub(crate) runtime: tokio::runtime::Handle,
    pub(crate) one_at_a_time: Arc<tokio::sync::Mutex<()>>,
}

impl Checker {
    /// A checker on the current Tokio runtime (the server's).
    pub fn new(runtime: tokio::runtime::Handle) -> Checker {
        Checker { runtime, one_at_a_time: Arc::new(tokio::sync::Mutex::new(())) }
    }
}

/// Whether a check of a machine is already on its way (shared by its entry and the check).
pub type Due = Arc<AtomicBool>;

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::Severity;
    use rafcon_model::builder::Builder;

    #[test]
    fn a_problem_of_the_files_stays_while_its_state_is_in_the_machine_and_goes_with_it() {
        let mut b = Builder::new(StateType::Hierarchy, "root");
        let root = b.root();
        let content = std::sync::Arc::new(rafcon_model::State::new(StateType::Execution, "inside"));
        let lib = rafcon_model::edit::library_state("lib", rafcon_model::LibraryState::new("here", "lib"), content);
        let lib = b.add(&root, lib).unwrap();
        let sm = b.finish();
        let mut missing = Diagnostic::new(Severity::Error, "library-missing", "not mounted");
        missing.state_path = Some(lib.child(&rafcon_model::StateId::new("INSIDE")));
        let p = Problems { of_files: vec![missing.clone()], now: vec![missing.clone()] };
        assert!(p.recheck(&sm, &HashMap::new()).contains(&missing), "inside a library that is still there");
        let mut without = sm.clone();
        let edit = rafcon_model::Edit::RemoveState { path: lib.clone() };
        rafcon_model::EditHistory::new().apply(&mut without, edit).unwrap();
        assert!(!p.recheck(&without, &HashMap::new()).contains(&missing), "gone with its state");
    }
}
