//! Where the branches of a concurrency state report their results, and where it takes them from.

use super::Finished;
use crate::activation::Activation;
use crate::bus::lock;
use crate::history::RecordId;
use crate::ports::PortValues;
use rafcon_model::OutcomeId;
use std::sync::{Arc, Condvar, Mutex, PoisonError};

/// A branch's result and the last history record it wrote.
pub(super) type BranchDone = (Finished, Option<RecordId>);

/// Where the branches of a concurrency state report, and where the container takes their results from:
/// in the order they finished (barrier) or in child order (preemptive), as RAFCON joins them. The container
/// is woken only when what it waits for has come (not once per branch: with a hundred branches those
/// wake-ups alone took longer than the whole preemption).
pub(super) struct Collector {
    state: Mutex<Reports>,
    cond: Condvar,
    /// Take results in the order they came, else in child order.
    arrival: bool,
    /// The concurrency state: told whether it goes on (it is at rest only while it waits for a branch that
    /// has not finished).
    owner: Arc<Activation>,
}

pub(super) struct Reports {
    slots: Vec<Option<BranchDone>>,
    /// Child indices in the order they reported.
    order: Vec<usize>,
    /// How many results the container has taken.
    taken: usize,
    /// The container waits for this many reports (`wait_count`) or for its next result (`take`).
    want: Option<Want>,
}

#[derive(Clone, Copy)]
pub(super) enum Want {
    Count(usize),
    Next,
}

impl Reports {
    /// The index of the next result the container takes, if it is there.
    pub(super) fn ready(&self, arrival: bool) -> Option<usize> {
        let k = self.taken;
        if arrival { self.order.get(k).copied() } else { self.slots.get(k).and_then(|s| s.as_ref()).map(|_| k) }
    }
}

impl Collector {
    pub(super) fn new(n: usize, arrival: bool, owner: Arc<Activation>) -> Collector {
        let reports =
            Reports { slots: (0..n).map(|_| None).collect(), order: Vec::with_capacity(n), taken: 0, want: None };
        owner.set_busy(true);
        Collector { state: Mutex::new(reports), cond: Condvar::new(), arrival, owner }
    }

    /// Branch `i` reports (`branch`: its activation, then marked as reported).
    pub(super) fn put(&self, i: usize, done: Finished, last: Option<RecordId>, branch: Option<&Activation>) {
        let wake = {
            let mut st = lock(&self.state);
            if i >= st.slots.len() || st.order.contains(&i) {
                return;
            }
            st.slots[i] = Some((done, last));
            st.order.push(i);
            let ready = st.ready(self.arrival).is_some();
            let wake = match st.want {
                Some(Want::Count(k)) => st.order.len() >= k,
                Some(Want::Next) => ready,
                None => false,
            };
            if wake {
                // It goes on now (set before it wakes, so that it is never seen at rest in between).
                self.owner.set_busy(true);
            }
            if let Some(b) = branch {
                // (after the owner's flag: whoever sees the branch reported sees the owner busy)
                b.set_reported();
            }
            wake
        };
        if wake {
            self.cond.notify_all();
        }
    }

    /// Waits until `k` branches have reported.
    pub(super) fn wait_count(&self, k: usize) {
        let mut st = lock(&self.state);
        let k = k.min(st.slots.len());
        while st.order.len() < k {
            st.want = Some(Want::Count(k));
            self.owner.set_busy(false);
            st = self.cond.wait(st).unwrap_or_else(PoisonError::into_inner);
        }
        st.want = None;
        self.owner.set_busy(true);
    }

    /// The next result: in the order the branches finished, or in child order. Every branch reports
    /// exactly once, so this returns once per child.
    pub(super) fn take(&self) -> (usize, BranchDone) {
        let mut st = lock(&self.state);
        let i = loop {
            if st.taken >= st.slots.len() {
                // More takes than children: nothing to give (not reached).
                return (0, (Finished::new(OutcomeId::ABORTED, Arc::default()), None));
            }
            if let Some(i) = st.ready(self.arrival) {
                break i;
            }
            st.want = Some(Want::Next);
            self.owner.set_busy(false);
            st = self.cond.wait(st).unwrap_or_else(PoisonError::into_inner);
        };
        st.want = None;
        st.taken += 1;
        self.owner.set_busy(true);
        let done = st.slots[i].take().unwrap_or_else(|| (Finished::new(OutcomeId::ABORTED, Arc::default()), None));
        (i, done)
    }

    /// The order the branches reported in.
    pub(super) fn order(&self) -> Vec<usize> {
        lock(&self.state).order.clone()
    }
}

/// A branch's duty to report: if its job is dropped without running, it reports an abort.
pub(super) struct Slot {
    collector: Arc<Collector>,
    index: usize,
    /// The branch's activation.
    act: Arc<Activation>,
    first: Option<RecordId>,
    done: bool,
}

impl Slot {
    /// Branch `index`'s duty to report to `collector` (`first`: its last record before it runs).
    pub(super) fn new(collector: Arc<Collector>, index: usize, act: Arc<Activation>, first: Option<RecordId>) -> Slot {
        Slot { collector, index, act, first, done: false }
    }

    pub(super) fn put(&mut self, done: Finished, last: Option<RecordId>) {
        self.done = true;
        self.collector.put(self.index, done, last, Some(&self.act));
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        if !self.done {
            let aborted = Finished::new(OutcomeId::ABORTED, Arc::new(PortValues::new()));
            self.collector.put(self.index, aborted, self.first, Some(&self.act));
        }
    }
}
