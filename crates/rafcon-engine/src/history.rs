//! The in-memory execution history of one run (spec 5.13): RAFCON's records in the order they were
//! written, linked per branch. Records hold what a child's run *changed* in its container's scoped data
//! (with the values it replaced), never a copy of the whole table, so the table at any record can be
//! restored forward or backward at the cost of the changes in between.

use crate::bus::lock;
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData};
use crate::status::CallType;
use rafcon_model::{Outcome, OutcomeId, State, StateId, StatePath};
use std::sync::{Arc, Mutex};

/// Index of a record in its history.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RecordId(pub u32);

#[derive(Clone, Debug)]
pub enum RecordKind {
    /// `StateMachineStartItem`.
    Start,
    /// `CallItem`.
    Call(CallType),
    /// `ReturnItem` with the final outcome's id (its name: [`Record::outcome`]).
    Return(CallType, OutcomeId),
    /// `ConcurrencyItem`: one sub-history per child, keyed by child id (not by child order, spec 5.12),
    /// each given by its first record.
    Concurrency(Vec<(StateId, RecordId)>),
}

#[derive(Clone, Debug)]
pub struct Record {
    pub id: RecordId,
    /// The previous record in the same branch (RAFCON's linked list; a branch's first record links to its
    /// concurrency record).
    pub prev: Option<RecordId>,
    pub kind: RecordKind,
    pub path: Arc<StatePath>,
    /// The state as it was when the record was written.
    pub state: Arc<State>,
    /// RAFCON's run id (shared by call and return of one activation).
    pub activation: u64,
    /// Seconds since the Unix epoch.
    pub time: f64,
    /// Inputs (call records) or outputs (return records).
    pub data: Arc<PortValues>,
    /// The container run whose scoped data `changes` apply to (its activation id), 0 if none.
    pub scope: u64,
    /// What this step wrote into that scoped data, with the entries it replaced.
    pub changes: Vec<ScopedChange>,
}

impl Record {
    /// The outcome of a return record, with its name from the state.
    pub fn outcome(&self) -> Option<Outcome> {
        match &self.kind {
            RecordKind::Return(_, id) => {
                Some(self.state.outcomes.get(id).cloned().unwrap_or(Outcome { id: *id, name: String::new() }))
            }
            _ => None,
        }
    }
}

/// Records are kept in chunks of this many, so that a long run never moves its whole history in memory.
const CHUNK: usize = 4096;

/// Append-only storage in fixed-size chunks.
#[derive(Default)]
struct Chunks {
    chunks: Vec<Vec<Record>>,
    len: usize,
}

impl Chunks {
    fn push(&mut self, r: Record) {
        if self.chunks.last().is_none_or(|c| c.len() == CHUNK) {
            self.chunks.push(Vec::with_capacity(CHUNK));
        }
        if let Some(c) = self.chunks.last_mut() {
            c.push(r);
            self.len += 1;
        }
    }

    fn get(&self, i: usize) -> Option<&Record> {
        self.chunks.get(i / CHUNK)?.get(i % CHUNK)
    }

    fn get_mut(&mut self, i: usize) -> Option<&mut Record> {
        self.chunks.get_mut(i / CHUNK)?.get_mut(i % CHUNK)
    }

    fn iter(&self) -> impl DoubleEndedIterator<Item = &Record> {
        self.chunks.iter().flatten()
    }
}

/// The history of one run. Appending takes a short lock; concurrent branches append to the same history.
#[derive(Default)]
pub struct History {
    records: Mutex<Chunks>,
}

/// What a record is about, given when it is written.
pub(crate) struct NewRecord {
    pub prev: Option<RecordId>,
    pub kind: RecordKind,
    pub path: Arc<StatePath>,
    pub state: Arc<State>,
    pub activation: u64,
    pub data: Arc<PortValues>,
    pub scope: u64,
    pub changes: Vec<ScopedChange>,
}

impl History {
    pub fn new() -> History {
        History::default()
    }

    pub(crate) fn push(&self, r: NewRecord) -> RecordId {
        let mut recs = lock(&self.records);
        let id = RecordId(recs.len as u32);
        recs.push(Record {
            id,
            prev: r.prev,
            kind: r.kind,
            path: r.path,
            state: r.state,
            activation: r.activation,
            time: crate::events::now_s(),
            data: r.data,
            scope: r.scope,
            changes: r.changes,
        });
        id
    }

    pub(crate) fn set_branches(&self, id: RecordId, branches: Vec<(StateId, RecordId)>) {
        if let Some(r) = lock(&self.records).get_mut(id.0 as usize) {
            r.kind = RecordKind::Concurrency(branches);
        }
    }

    pub fn len(&self) -> usize {
        lock(&self.records).len
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn get(&self, id: RecordId) -> Option<Record> {
        lock(&self.records).get(id.0 as usize).cloned()
    }

    /// A copy of every record, in writing order.
    pub fn records(&self) -> Vec<Record> {
        lock(&self.records).iter().cloned().collect()
    }

    /// The scoped data of container run `scope` right after record `at` was written: its changes are
    /// replayed in writing order (which is the order they were made in, since a container writes its own
    /// table from its own thread).
    pub fn scoped_data_at(&self, scope: u64, at: RecordId) -> ScopedData {
        let recs = lock(&self.records);
        let mut t = ScopedData::new();
        for r in recs.iter().take(at.0 as usize + 1) {
            if r.scope == scope {
                t.apply(&r.changes);
            }
        }
        t
    }

    /// Steps the table of `scope` back from "after `from`" to "after `to`" (`to` < `from`), undoing the
    /// changes in between — how a backward step restores scoped data.
    pub fn revert_scoped_data(&self, table: &mut ScopedData, scope: u64, from: RecordId, to: RecordId) {
        let recs = lock(&self.records);
        let upto: Vec<&Record> = recs.iter().take(from.0 as usize + 1).skip(to.0 as usize + 1).collect();
        for r in upto.into_iter().rev() {
            if r.scope == scope {
                table.revert(&r.changes);
            }
        }
    }
}
