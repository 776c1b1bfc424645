//! Problems: what `rafcon validate` finds in each open machine, in the snapshot and kept current while the
//! machine is edited — the model's checks are redone in the background after each change (a `problems`
//! event when the list changed), what the files showed at loading stays while its state is in the machine.

use crate::Server;
use crate::protocol::Event;
use rafcon_model::{Diagnostic, StateMachine, StatePath, StateType};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Edits in quick succession (a drag, a script's insertions) are checked once, this long after the first.
const SETTLE: Duration = Duration::from_millis(150);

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
    fn recheck(&self, sm: &StateMachine, folders: &HashMap<StatePath, PathBuf>) -> Vec<Diagnostic> {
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

/// The errors of an open machine as it is now, checked afresh (not the last list published): what refuses a
/// start. `None`: no such machine.
pub fn errors_now(server: &Server, machine_id: &str) -> Option<Vec<Diagnostic>> {
    let (_, now) = checked_now(server, machine_id)?;
    Some(now.into_iter().filter(Diagnostic::is_error).collect())
}

/// The problems of an open machine as the view has them, and as they are now.
fn checked_now(server: &Server, machine_id: &str) -> Option<(Problems, Vec<Diagnostic>)> {
    let e = server.machines.get(machine_id)?;
    let (sm, folders) = {
        let g = crate::lock(&e);
        (g.snapshot(), g.folders.clone())
    };
    let known = server.hub.update(|w| w.machines.get(machine_id).map(|v| v.problems.clone()))?;
    let now = known.recheck(&sm, &folders);
    Some((known, now))
}

/// Runs the checks of changed machines in the background, one at a time, so that a later check always sees
/// a later model than an earlier one.
pub struct Checker {
    runtime: tokio::runtime::Handle,
    one_at_a_time: Arc<tokio::sync::Mutex<()>>,
}

impl Checker {
    /// A checker on the current Tokio runtime (the server's).
    pub fn new(runtime: tokio::runtime::Handle) -> Checker {
        Checker { runtime, one_at_a_time: Arc::new(tokio::sync::Mutex::new(())) }
    }
}

/// Whether a check of a machine is already on its way (shared by its entry and the check).
pub type Due = Arc<AtomicBool>;

/// Checks machine `machine_id` again soon, unless a check is already on its way (`due`, its entry's);
/// publishes a `problems` event if the list changed. Called after every change of the model (edit, undo,
/// redo), from any thread.
pub fn schedule(server: &Arc<Server>, machine_id: &str, due: &Due) {
    if due.swap(true, Ordering::AcqRel) {
        return;
    }
    let runtime = server.problems.runtime.clone();
    let serial = server.problems.one_at_a_time.clone();
    let (server, id, due) = (server.clone(), machine_id.to_string(), due.clone());
    runtime.spawn(async move {
        tokio::time::sleep(SETTLE).await;
        let _one = serial.lock().await;
        // Changes from here on schedule a check of their own.
        due.store(false, Ordering::Release);
        let (s, id2) = (server.clone(), id.clone());
        let Ok(Some(problems)) = tokio::task::spawn_blocking(move || {
            let (known, now) = checked_now(&s, &id2)?;
            (now != known.now).then_some(now)
        })
        .await
        else {
            return;
        };
        let event = Event::Problems { machine_id: id.clone(), problems: problems.clone() };
        server.hub.publish(event, |w| {
            if let Some(v) = w.machines.get_mut(&id) {
                v.problems.now = problems;
            }
        });
    });
}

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
