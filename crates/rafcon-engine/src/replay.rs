//! Start from a history point (spec 5.10.2): from the records of an earlier run and one of its `Call
//! EXECUTE` records, the scoped data every container on that record's path had when it called its child on
//! the path. Written once for every kind of history (the in-memory [`History`](crate::History), the file
//! history of `rafcon-history`): both describe their records as [`ReplayItem`]s.

use crate::history::{History, Record, RecordId, RecordKind};
use crate::scoped::{ScopedChange, ScopedKey};
use crate::status::CallType;
use rafcon_model::{StatePath, Value};
use std::collections::BTreeMap;

/// The data of a history point to start from (spec 5.10.2).
#[derive(Clone, Debug, Default)]
pub struct Replay {
    /// For each container on the path: the scoped-data entries it had when it called its child on the
    /// path, written over its freshly initialised scoped data when it starts.
    pub scoped: Vec<(StatePath, Vec<(ScopedKey, Value)>)>,
    /// Hold right before the selected state (RAFCON's "start from here"); `false` runs on to the end.
    pub hold: bool,
}

/// What kind of record an item is, as far as replaying needs to know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayKind {
    Start,
    Call(CallType),
    Return(CallType),
    Concurrency,
}

/// One history record, seen from the replay: borrowed from whatever holds the records.
#[derive(Clone, Copy, Debug)]
pub struct ReplayItem<'a> {
    pub id: RecordId,
    pub kind: ReplayKind,
    pub path: &'a StatePath,
    /// RAFCON's run id of the activation (a library state and its content share it).
    pub activation: u64,
    /// The container run whose scoped data `changes` apply to.
    pub scope: u64,
    pub changes: &'a [ScopedChange],
}

/// Why a record cannot be replayed from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReplayError {
    #[error("the history has no record {0}")]
    NoSuchRecord(u32),
    #[error("record {id} is a {what} record; only a Call EXECUTE record (a state about to run) can be started from")]
    NotACallExecute { id: u32, what: String },
    #[error("the history is incomplete: no Call CONTAINER record of run id {activation} precedes record {id}")]
    MissingContainer { id: u32, activation: u64 },
}

fn kind_name(k: ReplayKind) -> String {
    match k {
        ReplayKind::Start => "StateMachineStartItem".into(),
        ReplayKind::Call(c) => format!("Call {}", c.name()),
        ReplayKind::Return(c) => format!("Return {}", c.name()),
        ReplayKind::Concurrency => "ConcurrencyItem".into(),
    }
}

/// The path of the state recorded by Call EXECUTE record `selected`, and for each container on that path
/// (root first) the scoped data it had when it called its child on the path.
///
/// `items` are the records of one run in writing order. The table of container run X right after record
/// R is every change of the records with `scope == X` up to R, applied in order (the container writes its
/// table from its own thread, so writing order is the order of its writes). X's path is that of its `Call
/// CONTAINER` record; the container above it is the scope of the `Call EXECUTE` record with X's run id
/// (for a library state, the parent's record of the library state, whose content shares its run id).
///
/// The result holds before the selected state (`hold: true`), as RAFCON's "start from here" does.
pub fn replay_point(items: &[ReplayItem<'_>], selected: RecordId) -> Result<(StatePath, Replay), ReplayError> {
    let at = items.iter().rposition(|i| i.id == selected).ok_or(ReplayError::NoSuchRecord(selected.0))?;
    let sel = &items[at];
    if sel.kind != ReplayKind::Call(CallType::Execute) {
        return Err(ReplayError::NotACallExecute { id: selected.0, what: kind_name(sel.kind) });
    }
    let mut scoped = Vec::new();
    let (mut at, mut scope) = (at, sel.scope);
    // A root execution state writes its own EXECUTE records with scope 0: no container to restore.
    while scope != 0 {
        let container = items[..at]
            .iter()
            .rposition(|i| i.kind == ReplayKind::Call(CallType::Container) && i.activation == scope)
            .ok_or(ReplayError::MissingContainer { id: items[at].id.0, activation: scope })?;
        let mut table: BTreeMap<ScopedKey, Value> = BTreeMap::new();
        for item in items[container..=at].iter().filter(|i| i.scope == scope) {
            for c in item.changes {
                table.insert(c.key.clone(), c.new.value.clone());
            }
        }
        scoped.push((items[container].path.clone(), table.into_iter().collect::<Vec<_>>()));
        match items[..container]
            .iter()
            .rposition(|i| i.kind == ReplayKind::Call(CallType::Execute) && i.activation == scope)
        {
            Some(call) => {
                at = call;
                scope = items[call].scope;
            }
            // The root container: nobody called it.
            None => break,
        }
    }
    scoped.reverse();
    Ok((sel.path.clone(), Replay { scoped, hold: true }))
}

impl Record {
    /// The record as the replay sees it.
    pub fn replay_item(&self) -> ReplayItem<'_> {
        let kind = match &self.kind {
            RecordKind::Start => ReplayKind::Start,
            RecordKind::Call(c) => ReplayKind::Call(*c),
            RecordKind::Return(c, _) => ReplayKind::Return(*c),
            RecordKind::Concurrency(_) => ReplayKind::Concurrency,
        };
        ReplayItem {
            id: self.id,
            kind,
            path: &self.path,
            activation: self.activation,
            scope: self.scope,
            changes: &self.changes,
        }
    }
}

impl History {
    /// The state recorded by Call EXECUTE record `item` and the scoped data to start it with (spec 5.10.2,
    /// see [`replay_point`](crate::replay_point)).
    pub fn replay_point(&self, item: RecordId) -> Result<(StatePath, Replay), ReplayError> {
        self.with_records(|recs| {
            let items: Vec<ReplayItem<'_>> = recs.map(Record::replay_item).collect();
            replay_point(&items, item)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scoped::ScopedEntry;
    use rafcon_model::{DataPortId, StateId};

    fn change(owner: &str, port: i64, v: i64) -> ScopedChange {
        let owner = StateId::new(owner);
        ScopedChange {
            key: (owner.clone(), DataPortId(port)),
            old: None,
            new: ScopedEntry { value: Value::Int(v), seq: 0, writer: owner },
        }
    }

    #[test]
    fn every_container_on_the_path_gets_the_table_it_had_when_it_called_its_child() {
        let root = StatePath::parse("R").unwrap();
        let a = StatePath::parse("R/A").unwrap();
        let h = StatePath::parse("R/H").unwrap();
        let x = StatePath::parse("R/H/X").unwrap();
        let (init, a_out, h_init, late) =
            ([change("R", 1, 0)], [change("A", 2, 7)], [change("H", 3, 1)], [change("R", 1, 9)]);
        let item = |id: u32, kind, path, activation, scope, changes| ReplayItem {
            id: RecordId(id),
            kind,
            path,
            activation,
            scope,
            changes,
        };
        let (call, ret) = (ReplayKind::Call, ReplayKind::Return);
        let items = [
            item(0, ReplayKind::Start, &root, 0, 0, &[][..]),
            item(1, call(CallType::Container), &root, 1, 1, &init[..]),
            item(2, call(CallType::Execute), &a, 2, 1, &[]),
            item(3, ret(CallType::Execute), &a, 2, 1, &a_out[..]),
            item(4, call(CallType::Execute), &h, 3, 1, &[]),
            item(5, call(CallType::Container), &h, 3, 3, &h_init[..]),
            item(6, call(CallType::Execute), &x, 4, 3, &[]),
            item(7, ret(CallType::Execute), &x, 4, 3, &[]),
            item(8, ret(CallType::Container), &h, 3, 3, &[]),
            item(9, ret(CallType::Execute), &h, 3, 1, &late[..]),
        ];
        let (path, replay) = replay_point(&items, RecordId(6)).unwrap();
        assert_eq!(path, x);
        let rk = (StateId::new("R"), DataPortId(1));
        let ak = (StateId::new("A"), DataPortId(2));
        let hk = (StateId::new("H"), DataPortId(3));
        assert_eq!(
            replay.scoped,
            vec![
                (root.clone(), vec![(ak, Value::Int(7)), (rk.clone(), Value::Int(0))]),
                (h.clone(), vec![(hk, Value::Int(1))]),
            ],
            "R's later write (record 9) is not part of the point"
        );
        assert!(replay.hold);
        assert_eq!(replay_point(&items, RecordId(2)).unwrap().1.scoped, vec![(root, vec![(rk, Value::Int(0))])]);
    }

    #[test]
    fn only_call_execute_records_of_a_complete_history_can_be_started_from() {
        let root = StatePath::parse("R").unwrap();
        let a = StatePath::parse("R/A").unwrap();
        let items = [
            ReplayItem { id: RecordId(0), kind: ReplayKind::Start, path: &root, activation: 0, scope: 0, changes: &[] },
            ReplayItem {
                id: RecordId(1),
                kind: ReplayKind::Call(CallType::Execute),
                path: &a,
                activation: 2,
                scope: 1,
                changes: &[],
            },
        ];
        assert_eq!(
            replay_point(&items, RecordId(0)).unwrap_err(),
            ReplayError::NotACallExecute { id: 0, what: "StateMachineStartItem".into() }
        );
        assert_eq!(replay_point(&items, RecordId(5)).unwrap_err(), ReplayError::NoSuchRecord(5));
        assert_eq!(
            replay_point(&items, RecordId(1)).unwrap_err(),
            ReplayError::MissingContainer { id: 1, activation: 1 }
        );
    }
}
