//! A state machine: one root state plus the header of `statemachine.json` (spec 1.1, 2.4).

use crate::ids::{StateId, StatePath};
use crate::state::{State, StateKind};
use crate::value::Value;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The `used_rafcon_version` we write for machines we create: the RAFCON format version we implement.
pub const RAFCON_FORMAT_VERSION: &str = "2.4.0";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct StateMachine {
    /// The root state. Shared: a snapshot of the machine is a clone of this `Arc`.
    pub root: Arc<State>,
    /// `"%Y-%m-%d %H:%M:%S"` UTC, set when the machine was created.
    pub creation_time: String,
    /// The user's version of the machine (`state_machine_version`); legacy files hold the string `"None"`.
    pub version: Option<String>,
    /// The RAFCON version that wrote the files; kept as loaded (see docs/compatibility.md).
    pub used_rafcon_version: Option<String>,
    /// `sm_meta_data.json`; written only when it is a non-empty map.
    #[serde(deserialize_with = "crate::value::deserialize_meta")]
    pub meta: Value,
}

/// Where a path leads and why it stops, for error messages.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    #[error("state path is empty")]
    Empty,
    #[error("state path {0} does not start at the root state {1}")]
    NotUnderRoot(StatePath, StateId),
    #[error("state {missing} not found under {parent} (path {path})")]
    NotFound { path: StatePath, parent: StatePath, missing: StateId },
    #[error("state {0} is inside library state {1}: library contents cannot be edited here; open the library itself")]
    InsideLibrary(StatePath, StatePath),
}

impl StateMachine {
    pub fn new(root: State) -> StateMachine {
        StateMachine {
            root: Arc::new(root),
            creation_time: String::new(),
            version: None,
            used_rafcon_version: Some(RAFCON_FORMAT_VERSION.to_string()),
            meta: Value::empty_dict(),
        }
    }

    pub fn root_path(&self) -> StatePath {
        StatePath::root(self.root.id.clone())
    }

    /// The state at `path`, also inside library contents (`…/<library state id>/<library root id>/…`).
    pub fn state(&self, path: &StatePath) -> Result<&Arc<State>, PathError> {
        let ids = path.ids();
        let first = ids.first().ok_or(PathError::Empty)?;
        if *first != self.root.id {
            return Err(PathError::NotUnderRoot(path.clone(), self.root.id.clone()));
        }
        let mut cur = &self.root;
        for (i, id) in ids.iter().enumerate().skip(1) {
            let next = match &cur.kind {
                StateKind::Library(l) => l.content.as_ref().filter(|c| c.id == *id),
                _ => cur.child(id),
            };
            cur = next.ok_or_else(|| PathError::NotFound {
                path: path.clone(),
                parent: StatePath(ids[..i].to_vec()),
                missing: id.clone(),
            })?;
        }
        Ok(cur)
    }

    /// Mutable access to the state at `path`, copying the shared states along the way. Library contents
    /// are read-only.
    pub fn state_mut(&mut self, path: &StatePath) -> Result<&mut State, PathError> {
        // Check first, so that a failing lookup copies nothing.
        self.state(path)?;
        let ids = path.ids();
        let mut cur = Arc::make_mut(&mut self.root);
        for (i, id) in ids.iter().enumerate().skip(1) {
            if matches!(cur.kind, StateKind::Library(_)) {
                return Err(PathError::InsideLibrary(path.clone(), StatePath(ids[..i].to_vec())));
            }
            let child = cur.container_mut().and_then(|c| c.states.get_mut(id)).ok_or_else(|| PathError::NotFound {
                path: path.clone(),
                parent: StatePath(ids[..i].to_vec()),
                missing: id.clone(),
            })?;
            cur = Arc::make_mut(child);
        }
        Ok(cur)
    }

    /// Replaces the shared state at `path` (its parent must be editable).
    pub fn replace_state(&mut self, path: &StatePath, state: Arc<State>) -> Result<Arc<State>, PathError> {
        match path.parent() {
            None => {
                self.state(path)?;
                Ok(std::mem::replace(&mut self.root, state))
            }
            Some(parent_path) => {
                let id = path.last().ok_or(PathError::Empty)?.clone();
                let parent = self.state_mut(&parent_path)?;
                let slot = parent.container_mut().and_then(|c| c.states.get_mut(&id)).ok_or_else(|| {
                    PathError::NotFound { path: path.clone(), parent: parent_path.clone(), missing: id.clone() }
                })?;
                Ok(std::mem::replace(slot, state))
            }
        }
    }

    /// The names along a path (`counter demo/Init`), for messages.
    pub fn names_of(&self, path: &StatePath) -> String {
        let mut names = Vec::new();
        for i in 1..=path.len() {
            match self.state(&StatePath(path.ids()[..i].to_vec())) {
                Ok(s) => names.push(s.name.clone()),
                Err(_) => names.push("?".into()),
            }
        }
        names.join("/")
    }

    /// Visits every state (depth first, children in order), with its path. Library contents are visited too
    /// when `into_libraries` is set.
    pub fn walk(&self, into_libraries: bool, f: &mut dyn FnMut(&StatePath, &Arc<State>)) {
        fn rec(s: &Arc<State>, path: &StatePath, into: bool, f: &mut dyn FnMut(&StatePath, &Arc<State>)) {
            f(path, s);
            for c in s.children() {
                rec(c, &path.child(&c.id), into, f);
            }
            if into && let Some(content) = s.library().and_then(|l| l.content.as_ref()) {
                rec(content, &path.child(&content.id), into, f);
            }
        }
        rec(&self.root, &self.root_path(), into_libraries, f);
    }

    /// Number of states (library contents not counted).
    pub fn count_states(&self) -> usize {
        self.root.count_states()
    }
}
