//! The open machines: each with its shared model, its modification history and where it lives on disk.
//! Every change goes through here, so that the hub's view and the events always follow the model.

use crate::hub::{Hub, MachineView};
use crate::problems::Problems;
use crate::protocol::{ChangeKind, Event};
use crate::sync::lock;
use rafcon_model::{Applied, Edit, EditError, EditHistory, State, StateMachine, StatePath};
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
    pub history: EditHistory,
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

    fn undo_list(&self) -> Vec<String> {
        self.history.done().iter().map(|a| a.edit.describe()).collect()
    }

    fn redo_list(&self) -> Vec<String> {
        self.history.undone().iter().rev().map(|a| a.edit.describe()).collect()
    }

    /// The view of this machine for snapshots.
    pub fn view(&self) -> MachineView {
        let mut v = MachineView::new(&self.id, self.path.clone(), self.snapshot());
        v.dirty = self.dirty();
        v.undo = self.undo_list();
        v.redo = self.redo_list();
        v
    }
}

#[derive(Default)]
pub struct Machines {
    next: AtomicU64,
    entries: Mutex<BTreeMap<String, Arc<Mutex<Entry>>>>,
}

/// How an edit came about, for the event.
pub enum Change<'a> {
    Edit(&'a Applied),
    Undo(&'a Applied),
    Redo(&'a Applied),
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
            history: EditHistory::new(),
            saved_root,
            folders,
            problems_due: Default::default(),
        };
        let mut view = entry.view();
        view.problems = problems;
        let event = Event::MachineOpened { machine_id: id.clone(), machine: Box::new(view.to_protocol()) };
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

/// Applies an edit (or undo/redo) to an entry and publishes it. The entry's lock must be held by the caller
/// (`entry`), which makes edits of one machine strictly ordered.
pub fn publish_change(hub: &Hub, entry: &Entry, change: Change<'_>, by: &str) {
    let sm = entry.snapshot();
    let applied = match change {
        Change::Edit(a) | Change::Undo(a) | Change::Redo(a) => a,
    };
    let (change, edit) = match change {
        Change::Edit(a) => (ChangeKind::Edit, &a.edit),
        // Undo applies the inverse, whose scope is the scope of the edit.
        Change::Undo(a) => (ChangeKind::Undo, &a.inverse),
        Change::Redo(a) => (ChangeKind::Redo, &a.edit),
    };
    let scope = applied.scope.clone();
    let dirty = entry.dirty();
    let undo = entry.undo_list();
    let redo = entry.redo_list();
    let event = Event::Edit {
        machine_id: entry.id.clone(),
        change,
        description: applied.edit.describe(),
        edit: Box::new(edit.clone()),
        state: scope.as_ref().and_then(|p| sm.state(p).ok()).cloned(),
        scope,
        model_meta: sm.meta.clone(),
        dirty,
        undo_count: undo.len(),
        redo_count: redo.len(),
        by: by.to_string(),
    };
    let id = entry.id.clone();
    hub.publish(event, move |w| {
        if let Some(v) = w.machines.get_mut(&id) {
            v.set_model(sm);
            v.dirty = dirty;
            v.undo = undo;
            v.redo = redo;
        }
    });
}

/// Applies an edit to the shared model of an entry.
pub fn apply_edit(entry: &mut Entry, edit: Edit) -> Result<Applied, EditError> {
    let mut sm = entry.sm.write().unwrap_or_else(|e| e.into_inner());
    entry.history.apply(&mut sm, edit).cloned()
}

pub fn undo(entry: &mut Entry) -> Result<Option<Applied>, EditError> {
    let mut sm = entry.sm.write().unwrap_or_else(|e| e.into_inner());
    entry.history.undo(&mut sm).map(|a| a.cloned())
}

pub fn redo(entry: &mut Entry) -> Result<Option<Applied>, EditError> {
    let mut sm = entry.sm.write().unwrap_or_else(|e| e.into_inner());
    entry.history.redo(&mut sm).map(|a| a.cloned())
}

/// The state at `path` of an entry.
pub fn state_at(entry: &Entry, path: &StatePath) -> Result<Arc<State>, rafcon_model::PathError> {
    entry.snapshot().state(path).cloned()
}
