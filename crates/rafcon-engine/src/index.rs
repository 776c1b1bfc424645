//! Per-container lookup tables, built once per version of a container: transitions by (child, outcome),
//! the start transition, and the data flows ending at each port. A live edit that changes the container
//! gives it a new version (a new `Arc`), and only then is the index rebuilt. The engine keeps the tables
//! of the machine's containers between runs ([`IndexCache`]), built when the machine is attached.

use crate::bus::lock;
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{DataPortId, OutcomeId, State, StateId, Transition};
use std::sync::{Arc, Mutex};

/// Where a transition leads.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Target {
    Child(StateId),
    /// One of the container's own outcomes.
    Outcome(OutcomeId),
    /// A broken transition (no target); treated as missing.
    Nowhere,
}

/// The sources of one port: usually exactly one, kept without a separate allocation.
pub(crate) enum Sources {
    One([(StateId, DataPortId); 1]),
    Many(Vec<(StateId, DataPortId)>),
}

impl Sources {
    fn push(&mut self, src: (StateId, DataPortId)) {
        match self {
            Sources::One([first]) => *self = Sources::Many(vec![first.clone(), src]),
            Sources::Many(v) => v.push(src),
        }
    }

    fn as_slice(&self) -> &[(StateId, DataPortId)] {
        match self {
            Sources::One(one) => one,
            Sources::Many(v) => v,
        }
    }
}

pub(crate) struct ContainerIndex {
    pub state: Arc<State>,
    start: Option<Target>,
    transitions: FxHashMap<(StateId, OutcomeId), Target>,
    /// Target port (a child input, a container output or scoped variable) → source ports.
    into: FxHashMap<(StateId, DataPortId), Sources>,
    /// Child output port → scoped variables of the container it flows into.
    to_scoped: FxHashMap<(StateId, DataPortId), Vec<DataPortId>>,
}

fn target(container: &StateId, t: &Transition) -> Target {
    match (&t.to_state, t.to_outcome) {
        (Some(s), Some(o)) if s == container => Target::Outcome(o),
        (Some(s), None) if s != container => Target::Child(s.clone()),
        // `to_state` = a child with an outcome, or the container without one: RAFCON's rules reject these;
        // follow the state if it is a child, else the outcome.
        (Some(s), Some(_)) => Target::Child(s.clone()),
        (None, Some(o)) => Target::Outcome(o),
        _ => Target::Nowhere,
    }
}

impl ContainerIndex {
    pub fn build(state: &Arc<State>) -> ContainerIndex {
        let mut idx = ContainerIndex {
            state: state.clone(),
            start: None,
            transitions: FxHashMap::default(),
            into: FxHashMap::default(),
            to_scoped: FxHashMap::default(),
        };
        let Some(c) = state.container() else { return idx };
        let me = &state.id;
        idx.transitions.reserve(c.transitions.len());
        for t in c.transitions.values() {
            match (&t.from_state, t.from_outcome) {
                (None, None) => idx.start = Some(target(me, t)),
                (Some(from), Some(o)) => {
                    idx.transitions.entry((from.clone(), o)).or_insert_with(|| target(me, t));
                }
                _ => {}
            }
        }
        idx.into.reserve(c.data_flows.len());
        for f in c.data_flows.values() {
            let src = (f.from_state.clone(), f.from_key);
            match idx.into.entry((f.to_state.clone(), f.to_key)) {
                std::collections::hash_map::Entry::Occupied(mut e) => e.get_mut().push(src),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(Sources::One([src]));
                }
            }
            if f.to_state == *me && f.from_state != *me && c.scoped_variables.contains_key(&f.to_key) {
                idx.to_scoped.entry((f.from_state.clone(), f.from_key)).or_default().push(f.to_key);
            }
        }
        idx
    }

    pub fn start(&self) -> Option<&Target> {
        self.start.as_ref()
    }

    pub fn transition(&self, from: &StateId, outcome: OutcomeId) -> Option<&Target> {
        // The tuple key needs an owned id; cloning it is one reference count.
        self.transitions.get(&(from.clone(), outcome))
    }

    pub fn sources(&self, to: &StateId, port: DataPortId) -> &[(StateId, DataPortId)] {
        self.into.get(&(to.clone(), port)).map_or(&[], Sources::as_slice)
    }

    pub fn scoped_targets(&self, from: &StateId, port: DataPortId) -> &[DataPortId] {
        self.to_scoped.get(&(from.clone(), port)).map_or(&[], Vec::as_slice)
    }
}

/// The indices of the containers of one machine, by container version (the address of its `Arc`, which
/// the entry keeps alive, so the address cannot be reused while it is cached).
#[derive(Default)]
pub(crate) struct IndexCache {
    map: Mutex<FxHashMap<usize, Arc<ContainerIndex>>>,
}

impl IndexCache {
    /// The index of this version of a container.
    pub fn get(&self, state: &Arc<State>) -> Arc<ContainerIndex> {
        let key = Arc::as_ptr(state) as usize;
        if let Some(idx) = lock(&self.map).get(&key) {
            return idx.clone();
        }
        let idx = Arc::new(ContainerIndex::build(state));
        lock(&self.map).insert(key, idx.clone());
        idx
    }

    /// Builds the indices of every container under `root` (library contents included).
    pub fn fill(&self, root: &Arc<State>) {
        if root.container().is_some() {
            self.get(root);
        }
        for child in root.children() {
            self.fill(child);
        }
        if let Some(content) = root.library().and_then(|l| l.content.as_ref()) {
            self.fill(content);
        }
    }

    /// Forgets the versions nobody else holds any more (replaced by edits). A stale container's entry
    /// holds its children: they are seen to be stale once it is gone, hence the repetition.
    pub fn prune(&self) {
        let mut map = lock(&self.map);
        loop {
            let before = map.len();
            map.retain(|_, idx| Arc::strong_count(&idx.state) > 1);
            if map.len() == before {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::StateType;

    fn nested() -> Arc<State> {
        let mut root = State::new(StateType::Hierarchy, "root");
        let inner = State::new(StateType::Hierarchy, "inner");
        root.container_mut().unwrap().states.insert(inner.id.clone(), Arc::new(inner));
        Arc::new(root)
    }

    #[test]
    fn a_container_version_is_indexed_once_and_a_new_version_anew() {
        let cache = IndexCache::default();
        let root = nested();
        cache.fill(&root);
        assert_eq!(lock(&cache.map).len(), 2, "both containers are indexed when the machine is attached");
        assert!(Arc::ptr_eq(&cache.get(&root), &cache.get(&root)));
        let edited = Arc::new((*root).clone());
        assert!(!Arc::ptr_eq(&cache.get(&edited), &cache.get(&root)));
    }

    #[test]
    fn pruning_forgets_versions_replaced_by_edits_with_their_children() {
        let cache = IndexCache::default();
        let root = nested();
        cache.fill(&root);
        let kept = State::new(StateType::Hierarchy, "kept");
        let kept = Arc::new(kept);
        cache.get(&kept);
        drop(root);
        cache.prune();
        let map = lock(&cache.map);
        assert_eq!(map.len(), 1, "the replaced root and its child are gone, the live container stays");
        assert!(map.values().all(|i| Arc::ptr_eq(&i.state, &kept)));
    }
}
