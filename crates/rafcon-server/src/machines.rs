//! The open machines: each with its shared model, its modification history and where it lives on disk.
//! Every change goes through here, so that the hub's view and the events always follow the model.

use crate::hub::{Hub, MachineView};
use crate::problems::Problems;
use crate::protocol::{ChangeKind, Event};
use crate::sync::lock;
use crate::undo::{Modifications, Plan, UndoError};
use rafcon_model::{Applied, Edit, EditError, State, StateMachine, StatePath};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};

/// A model shared with the machine's execution engine.
pub type SharedMachine = Arc<RwLock<StateMachine>>;

/// One open machine.
pub struct Entry {
    pub id: String,
    pub path: Option<PathBuf>,
    pub sm: SharedMachine,
    /// The modification history: every user's edits, each user's undo and redo.
    pub history: Modifications,
    /// The root as last saved (or loaded): the machine is dirty when its root is another one.
    pub saved_root: Arc<State>,
    /// The folder of each state on disk (breakpoints are keyed by folder name, scripts named by file).
    pub folders: HashMap<StatePath, PathBuf>,
    /// A check of the machine's problems is on its way (`Server::schedule_check`).
    pub problems_due: crate::problems::Due,
}

impl Entry {
    pub fn snapshot(&self) -> StateMachine {
        self.sm.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn dirty(&self) -> bool {
        !Arc::ptr_eq(&self.snapshot().root, &self.saved_root)
    }

    /// The view of this machine for snapshots.
    pub fn view(&self) -> MachineView {
        let mut v = MachineView::new(&self.id, self.path.clone(), self.snapshot());
        v.dirty = self.dirty();
        v.lists = self.history.lists();
        v.modifications = self.history.modifications();
        v
    }
}

#[derive(Default)]
pub struct Machines {
    next: AtomicU64,
    entries: Mutex<BTreeMap<String, Arc<Mutex<Entry>>>>,
}

/// A change of the model, for its event.
pub struct Change {
    pub kind: ChangeKind,
    /// What was applied.
    pub edit: Edit,
    pub scope: Option<StatePath>,
    /// The description of the edit made, undone or redone.
    pub description: String,
    /// Its entry in the modification history.
    pub entry: u64,
}

impl Change {
    pub fn of_plan(kind: ChangeKind, plan: &Plan) -> Change {
        Change {
            kind,
            edit: plan.edit.clone(),
            scope: plan.scope.clone(),
            description: plan.description.clone(),
            entry: plan.id,
        }
    }
}

impl Machines {
    pub fn new() -> Machines {
        Machines::default()
    }

    /// Registers a machine and announces it.
    pub fn add(
        &self,
        hub: &Hub,
        sm: StateMachine,
        path: Option<PathBuf>,
        folders: HashMap<StatePath, PathBuf>,
        problems: Problems,
    ) -> String {
        let id = format!("m{}", self.next.fetch_add(1, Ordering::Relaxed) + 1);
        let saved_root = sm.root.clone();
        let sm = Arc::new(RwLock::new(sm));
        let entry = Entry {
            id: id.clone(),
            path,
            sm,
            history: Modifications::new(),
            saved_root,
            folders,
            problems_due: Default::default(),
        };
        let mut view = entry.view();
        view.problems = problems;
        let event = Event::MachineOpened { machine_id: id.clone(), machine: Box::new(view.to_protocol(None)) };
        lock(&self.entries).insert(id.clone(), Arc::new(Mutex::new(entry)));
        hub.publish(event, |w| {
            w.machines.insert(view.machine_id.clone(), view);
        });
        id
    }

    pub fn get(&self, id: &str) -> Option<Arc<Mutex<Entry>>> {
        lock(&self.entries).get(id).cloned()
    }

    pub fn ids(&self) -> Vec<String> {
        lock(&self.entries).keys().cloned().collect()
    }

    pub fn remove(&self, hub: &Hub, id: &str) -> bool {
        let removed = lock(&self.entries).remove(id).is_some();
        if removed {
            hub.publish(Event::MachineClosed { machine_id: id.to_string() }, |w| {
                w.machines.remove(id);
            });
        }
        removed
    }

    /// The open machine whose folder is `path`, if any.
    pub fn find_path(&self, path: &std::path::Path) -> Option<String> {
        let entries = lock(&self.entries);
        entries.values().find_map(|e| {
            let e = lock(e);
            (e.path.as_deref() == Some(path)).then(|| e.id.clone())
        })
    }
}

/// Publishes a change made to an entry (an edit, undo or redo) by user `by` ("script": the running
/// machine). The entry's lock must be held by the caller (`entry`), which makes changes of one machine
/// strictly ordered.
pub fn publish_change(hub: &Hub, entry: &Entry, change: Change, by: &str) {
    let sm = entry.snapshot();
    let dirty = entry.dirty();
    let lists = entry.history.lists();
    let (undo_count, redo_count) = lists.get(by).map_or((0, 0), |(u, r)| (u.len(), r.len()));
    let modifications = entry.history.modifications();
    let event = Event::Edit {
        machine_id: entry.id.clone(),
        change: change.kind,
        description: change.description,
        edit: Box::new(change.edit),
        state: change.scope.as_ref().and_then(|p| sm.state(p).ok()).cloned(),
        scope: change.scope,
        model_meta: sm.meta.clone(),
        dirty,
        undo_count,
        redo_count,
        by: by.to_string(),
        entry: change.entry,
    };
    let id = entry.id.clone();
    hub.publish(event, move |w| {
        if let Some(v) = w.machines.get_mut(&id) {
            v.set_model(sm);
            v.dirty = dirty;
            v.lists = lists;
            v.modifications = modifications;
        }
    });
}

/// Applies user `user`'s edit (`None`: a script's) to the shared model of an entry; the change to publish.
pub fn apply_edit(entry: &mut Entry, edit: Edit, user: Option<&str>) -> Result<(Applied, Change), EditError> {
    let mut sm = entry.sm.write().unwrap_or_else(|e| e.into_inner());
    let (applied, entry_id, description) = entry.history.apply(&mut sm, edit, user)?;
    let change = Change {
        kind: ChangeKind::Edit,
        edit: applied.edit.clone(),
        scope: applied.scope.clone(),
        description,
        entry: entry_id,
    };
    Ok((applied, change))
}

/// The undo (`undo`) or redo of `user`'s newest edit, computed without making it.
pub fn plan(entry: &Entry, user: &str, undo: bool) -> Result<Option<Plan>, UndoError> {
    let sm = entry.snapshot();
    if undo { entry.history.plan_undo(&sm, user) } else { entry.history.plan_redo(&sm, user) }
}

/// Makes a planned undo or redo.
pub fn commit(entry: &mut Entry, plan: Plan) {
    let mut sm = entry.sm.write().unwrap_or_else(|e| e.into_inner());
    entry.history.commit(&mut sm, plan);
}

/// The state at `path` of an entry.
pub fn state_at(entry: &Entry, path: &StatePath) -> Result<Arc<State>, rafcon_model::PathError> {
    entry.snapshot().state(path).cloned()
}
