//! The in-memory execution history of one run (spec 5.13): RAFCON's records in the order they were
//! written, linked per branch. Records hold what a child's run *changed* in its container's scoped data
//! (with the values it replaced), never a copy of the whole table, so the table at any record can be
//! restored forward or backward at the cost of the changes in between.

use crate::bus::lock;
use crate::events::RunId;
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData};
use crate::status::CallType;
use rafcon_model::{Outcome, OutcomeId, State, StateId, StatePath};
use std::collections::HashSet;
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
    /// `ReturnItem` with the outcome's id (its name: [`Record::outcome`]): the final outcome, except that a
    /// container's own return shows the outcome it had chosen when it ended — `None` if it ended (stopped,
    /// preempted at a decision point) before choosing one (RAFCON compat: spec 5.13, its `ReturnItem` copies
    /// `final_outcome` before the preemption sets it).
    Return(CallType, Option<OutcomeId>),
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
    /// Taken back by a backward step (RAFCON pops such records from its history).
    pub undone: bool,
}

impl Record {
    /// The outcome of a return record, with its name from the state.
    pub fn outcome(&self) -> Option<Outcome> {
        match &self.kind {
            RecordKind::Return(_, Some(id)) => {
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
    /// Records numbered so far (kept or not).
    numbered: usize,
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

/// Receives every record of every run in writing order, on the thread that wrote it (RAFCON's execution
/// history consumers; the file history uses it). It must return quickly: hand the record to a worker.
#[derive(Clone)]
pub struct RecordConsumer(pub Arc<ConsumeRecord>);

/// The function of a [`RecordConsumer`].
pub type ConsumeRecord = dyn Fn(RunId, &Record) + Send + Sync;

impl std::fmt::Debug for RecordConsumer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RecordConsumer")
    }
}

/// The history of one run. Appending takes a short lock; concurrent branches append to the same history.
#[derive(Default)]
pub struct History {
    records: Mutex<Chunks>,
    /// `false`: records are only numbered and handed to the consumer (in-memory history off).
    keep: bool,
    consumer: Option<(RunId, RecordConsumer)>,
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
        History { keep: true, ..History::default() }
    }

    /// A history that keeps its records (`keep`) and/or hands them to `consumer`.
    pub(crate) fn with(keep: bool, consumer: Option<(RunId, RecordConsumer)>) -> History {
        History { keep, consumer, ..History::default() }
    }

    /// Whether records are kept (backward stepping and `get_previously_executed_state` need them).
    pub fn keeps_records(&self) -> bool {
        self.keep
    }

    pub(crate) fn push(&self, r: NewRecord) -> RecordId {
        let mut recs = lock(&self.records);
        let id = RecordId(recs.numbered as u32);
        recs.numbered += 1;
        let record = Record {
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
            undone: false,
        };
        // The consumer is called under the lock, so that it sees records in their numbering order.
        if let Some((run, c)) = &self.consumer {
            (c.0)(*run, &record);
        }
        if self.keep {
            recs.push(record);
        }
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
            if r.scope == scope && !r.undone {
                t.apply(&r.changes);
            }
        }
        t
    }

    /// The writes that make container run `scope`'s scoped data as RAFCON's state object holds it, in the
    /// order they were made; each with whether the container made it when it started (its `Call CONTAINER`
    /// record: scoped variable defaults, inputs). What RAFCON's Python shows as `scoped_data` is made from
    /// these (keys in the order of their first write). Records taken back are left out, except what RAFCON
    /// keeps on the state while it steps back (spec 5.12): a child being run backwards still counts (its
    /// return's table is restored until its call is taken back too), and a container that left backwards
    /// keeps the table it started with.
    pub fn scoped_writes(&self, scope: u64) -> Vec<(bool, ScopedChange)> {
        let recs = lock(&self.records);
        let mine = || recs.iter().filter(|r| r.scope == scope);
        let live_calls: HashSet<u64> = mine()
            .filter(|r| !r.undone && matches!(r.kind, RecordKind::Call(CallType::Execute)))
            .map(|r| r.activation)
            .collect();
        mine()
            .filter(|r| match r.kind {
                _ if !r.undone => true,
                RecordKind::Call(CallType::Container) => true,
                RecordKind::Return(CallType::Execute, _) => live_calls.contains(&r.activation),
                _ => false,
            })
            .flat_map(|r| {
                let setup = matches!(r.kind, RecordKind::Call(CallType::Container));
                r.changes.iter().map(move |c| (setup, c.clone()))
            })
            .collect()
    }

    /// The newest activation of the container at `path` that wrote records (its scoped data's scope).
    pub fn last_container_run(&self, path: &StatePath) -> Option<u64> {
        let recs = lock(&self.records);
        recs.iter().rev().find(|r| r.scope == r.activation && r.scope != 0 && *r.path == *path).map(|r| r.activation)
    }

    /// Marks records as taken back by a backward step.
    pub(crate) fn mark_undone(&self, ids: &[RecordId]) {
        let mut recs = lock(&self.records);
        for id in ids {
            if let Some(r) = recs.get_mut(id.0 as usize) {
                r.undone = true;
            }
        }
    }

    /// The children a container run (activation `scope`) executed and that were not taken back, in order:
    /// each child's `Call EXECUTE` and, if it finished, its `Return EXECUTE`.
    pub(crate) fn executed_children(&self, scope: u64) -> Vec<(Record, Option<Record>)> {
        let recs = lock(&self.records);
        let mut out: Vec<(Record, Option<Record>)> = Vec::new();
        for r in recs.iter().filter(|r| r.scope == scope && !r.undone) {
            match r.kind {
                RecordKind::Call(CallType::Execute) => out.push((r.clone(), None)),
                RecordKind::Return(CallType::Execute, _) => {
                    if let Some(pair) =
                        out.iter_mut().rev().find(|(c, ret)| c.activation == r.activation && ret.is_none())
                    {
                        pair.1 = Some(r.clone());
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The newest `Return CONTAINER` record of container activation `activation` not taken back.
    pub(crate) fn container_return(&self, activation: u64) -> Option<Record> {
        let recs = lock(&self.records);
        recs.iter()
            .rev()
            .find(|r| {
                r.activation == activation && !r.undone && matches!(r.kind, RecordKind::Return(CallType::Container, _))
            })
            .cloned()
    }

    /// Marks every record of the state at `path` and of the states below it, from record `from` on, as
    /// taken back.
    pub(crate) fn mark_undone_below(&self, path: &StatePath, from: RecordId) {
        let mut recs = lock(&self.records);
        for i in from.0 as usize..recs.len {
            if let Some(r) = recs.get_mut(i)
                && path.is_prefix_of(&r.path)
            {
                r.undone = true;
            }
        }
    }

    /// The newest `Call CONTAINER` record of container activation `activation` not taken back.
    pub(crate) fn container_call(&self, activation: u64) -> Option<Record> {
        let recs = lock(&self.records);
        recs.iter()
            .rev()
            .find(|r| {
                r.activation == activation && !r.undone && matches!(r.kind, RecordKind::Call(CallType::Container))
            })
            .cloned()
    }

    /// The newest `ConcurrencyItem` of concurrency activation `activation` not taken back.
    pub(crate) fn concurrency_record(&self, activation: u64) -> Option<RecordId> {
        let recs = lock(&self.records);
        recs.iter()
            .rev()
            .find(|r| r.activation == activation && !r.undone && matches!(r.kind, RecordKind::Concurrency(_)))
            .map(|r| r.id)
    }

    /// Calls `f` with the records in writing order (locked meanwhile).
    pub(crate) fn with_records<R>(&self, f: impl FnOnce(&mut dyn Iterator<Item = &Record>) -> R) -> R {
        f(&mut lock(&self.records).iter())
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
