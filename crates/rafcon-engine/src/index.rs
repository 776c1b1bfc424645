//! Per-container lookup tables, built once per version of a container: for each child (by its position)
//! its transitions by outcome and the data flows ending at its ports; the start transition; the flows
//! ending at the container's own ports. A live edit that changes the container
//! gives it a new version (a new `Arc`), and only then is the index rebuilt. The engine keeps the tables
//! of the machine's containers between runs ([`IndexCache`]), built when the machine is attached.

use crate::bus::lock;
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{DataPortId, OutcomeId, State, StateId, Transition};
use std::sync::{Arc, Mutex};

/// Where a transition leads.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Target {
    /// A child, by its position in [`ContainerIndex::child_at`].
    Child(u32),
    /// One of the container's own outcomes.
    Outcome(OutcomeId),
    /// A state that is not a child (RAFCON's rules reject it; the run aborts there).
    Stranger(StateId),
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

/// What the container's loop needs of one child, found by position: no hashing on the way from a child
/// to its successor (in a container of 100,000 children the hash tables' cache misses dominated).
#[derive(Default)]
struct ChildPlan {
    /// By outcome of this child.
    transitions: Vec<(OutcomeId, Target)>,
    /// By input port of this child: where its values come from.
    inputs: Vec<(DataPortId, Sources)>,
    /// By output port of this child: the container's scoped variables it flows into.
    to_scoped: Vec<(DataPortId, Vec<DataPortId>)>,
}

pub(crate) struct ContainerIndex {
    pub state: Arc<State>,
    /// The children in the container's order.
    children: Vec<Arc<State>>,
    plans: Vec<ChildPlan>,
    position: FxHashMap<StateId, u32>,
    start: Option<Target>,
    /// The container's own ports (outputs, scoped variables) → source ports.
    own_into: FxHashMap<DataPortId, Sources>,
}

impl ContainerIndex {
    pub fn build(state: &Arc<State>) -> ContainerIndex {
        let mut idx = ContainerIndex {
            state: state.clone(),
            children: Vec::new(),
            plans: Vec::new(),
            position: FxHashMap::default(),
            start: None,
            own_into: FxHashMap::default(),
        };
        let Some(c) = state.container() else { return idx };
        let me = &state.id;
        idx.children = c.states.values().cloned().collect();
        idx.plans = (0..idx.children.len()).map(|_| ChildPlan::default()).collect();
        idx.position = c.states.keys().enumerate().map(|(i, id)| (id.clone(), i as u32)).collect();
        let target = |t: &Transition| match (&t.to_state, t.to_outcome) {
            (Some(s), Some(o)) if s == me => Target::Outcome(o),
            // `to_state` = a child with an outcome: RAFCON's rules reject it; follow the state.
            (Some(s), _) if s != me => match idx.position.get(s) {
                Some(&p) => Target::Child(p),
                None => Target::Stranger(s.clone()),
            },
            // The container without an outcome: treated as missing.
            (Some(_), None) => Target::Nowhere,
            (None, Some(o)) => Target::Outcome(o),
            _ => Target::Nowhere,
        };
        let mut plans = std::mem::take(&mut idx.plans);
        for t in c.transitions.values() {
            match (&t.from_state, t.from_outcome) {
                (None, None) => idx.start = Some(target(t)),
                (Some(from), Some(o)) => {
                    if let Some(&p) = idx.position.get(from) {
                        let plan = &mut plans[p as usize];
                        // The first transition of an outcome counts (as the map did).
                        if !plan.transitions.iter().any(|(oc, _)| *oc == o) {
                            plan.transitions.push((o, target(t)));
                        }
                    }
                }
                _ => {}
            }
        }
        for f in c.data_flows.values() {
            let src = (f.from_state.clone(), f.from_key);
            if f.to_state == *me {
                match idx.own_into.entry(f.to_key) {
                    std::collections::hash_map::Entry::Occupied(mut e) => e.get_mut().push(src),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        e.insert(Sources::One([src]));
                    }
                }
                if f.from_state != *me
                    && c.scoped_variables.contains_key(&f.to_key)
                    && let Some(&p) = idx.position.get(&f.from_state)
                {
                    let plan = &mut plans[p as usize];
                    match plan.to_scoped.iter_mut().find(|(port, _)| *port == f.from_key) {
                        Some((_, svs)) => svs.push(f.to_key),
                        None => plan.to_scoped.push((f.from_key, vec![f.to_key])),
                    }
                }
            } else if let Some(&p) = idx.position.get(&f.to_state) {
                let plan = &mut plans[p as usize];
                match plan.inputs.iter_mut().find(|(port, _)| *port == f.to_key) {
                    Some((_, sources)) => sources.push(src),
                    None => plan.inputs.push((f.to_key, Sources::One([src]))),
                }
            }
        }
        idx.plans = plans;
        idx
    }

    pub fn start(&self) -> Option<&Target> {
        self.start.as_ref()
    }

    /// The position of a child.
    pub fn position(&self, child: &StateId) -> Option<u32> {
        self.position.get(child).copied()
    }

    pub fn child_at(&self, pos: u32) -> &Arc<State> {
        &self.children[pos as usize]
    }

    /// The children in the container's order.
    pub fn children(&self) -> &[Arc<State>] {
        &self.children
    }

    /// Where outcome `outcome` of the child at `pos` leads.
    pub fn transition_at(&self, pos: u32, outcome: OutcomeId) -> Option<&Target> {
        let plan = self.plans.get(pos as usize)?;
        plan.transitions.iter().find(|(o, _)| *o == outcome).map(|(_, t)| t)
    }

    pub fn transition(&self, from: &StateId, outcome: OutcomeId) -> Option<&Target> {
        self.transition_at(self.position(from)?, outcome)
    }

    /// The sources of input `port` of the child at `pos`.
    pub fn sources_at(&self, pos: u32, port: DataPortId) -> &[(StateId, DataPortId)] {
        let Some(plan) = self.plans.get(pos as usize) else { return &[] };
        plan.inputs.iter().find(|(p, _)| *p == port).map_or(&[], |(_, s)| s.as_slice())
    }

    /// The sources of the container's own port `port` (an output or a scoped variable).
    pub fn own_sources(&self, port: DataPortId) -> &[(StateId, DataPortId)] {
        self.own_into.get(&port).map_or(&[], Sources::as_slice)
    }

    /// The scoped variables output `port` of the child at `pos` flows into.
    pub fn scoped_targets_at(&self, pos: u32, port: DataPortId) -> &[DataPortId] {
        let Some(plan) = self.plans.get(pos as usize) else { return &[] };
        plan.to_scoped.iter().find(|(p, _)| *p == port).map_or(&[], |(_, v)| v.as_slice())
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
