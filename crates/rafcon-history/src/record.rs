//! One history record as the file holds it (RAFCON's shelve entry, spec 5.13), and how an engine record
//! becomes one: names instead of port ids for the data, the path by names, the names of scoped entries.

use rafcon_engine::{CallType, Record, RecordId, RecordKind, ReplayItem, ReplayKind, ScopedChange, ScopedEntry};
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{DataPortId, State, StateId, StatePath, Value};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// RAFCON's record classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ItemType {
    StateMachineStart,
    Call,
    Return,
    Concurrency,
}

impl ItemType {
    /// RAFCON's class name (`item_type` of the shelve file).
    pub fn name(self) -> &'static str {
        match self {
            ItemType::StateMachineStart => "StateMachineStartItem",
            ItemType::Call => "CallItem",
            ItemType::Return => "ReturnItem",
            ItemType::Concurrency => "ConcurrencyItem",
        }
    }

    pub fn parse(s: &str) -> Option<ItemType> {
        [ItemType::StateMachineStart, ItemType::Call, ItemType::Return, ItemType::Concurrency]
            .into_iter()
            .find(|t| t.name() == s)
    }
}

pub(crate) fn parse_call_type(s: &str) -> Option<CallType> {
    [CallType::Execute, CallType::Container].into_iter().find(|c| c.name() == s)
}

/// One run in a file.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Number of the run in the file (1, 2, … in the order they were written).
    pub run: u64,
    /// The machine folder, as given to `rafcon run`.
    pub machine_path: String,
    pub root_name: String,
    /// Seconds since the Unix epoch.
    pub start_time: f64,
    /// The rafcon-rs version that wrote the run.
    pub rafcon_version: String,
}

/// One record.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryRecord {
    pub run: u64,
    /// The record's number in its run (the engine's [`RecordId`]).
    pub id: u32,
    /// The previous record of the same branch (a branch's first record links to its concurrency record).
    pub prev: Option<u32>,
    pub item_type: ItemType,
    /// `EXECUTE` or `CONTAINER`; RAFCON gives the start record `EXECUTE`, a concurrency record `CONTAINER`.
    pub call_type: CallType,
    /// State ids from the root (`""` for the start record, as RAFCON writes it).
    pub path: StatePath,
    /// The same path in state names.
    pub path_by_name: String,
    pub state_name: String,
    /// RAFCON's class name of the state (`ExecutionState`, …; `StateMachine` for the start record).
    pub state_type: String,
    /// RAFCON's run id: shared by the call and return of one activation, and by a library state and its
    /// content.
    pub activation: u64,
    /// Seconds since the Unix epoch.
    pub timestamp: f64,
    /// Inputs (call records) or outputs (return records) by port name, in port order; `error` last.
    pub data: Vec<(String, Value)>,
    /// The outcome of a return record: id and name.
    pub outcome: Option<(i64, String)>,
    /// The container run (its activation) whose scoped data `changes` apply to; 0 if none.
    pub scope: u64,
    /// What the step wrote into that scoped data, with the entries it replaced.
    pub changes: Vec<ScopedChange>,
    /// The name of each change's entry (scoped variable or port), where it was known; parallel to
    /// `changes`.
    pub change_names: Vec<Option<String>>,
}

impl HistoryRecord {
    /// `Call EXECUTE`, `Return CONTAINER`, `StateMachineStartItem`, `ConcurrencyItem`.
    pub fn kind_name(&self) -> String {
        match self.item_type {
            ItemType::Call => format!("Call {}", self.call_type.name()),
            ItemType::Return => format!("Return {}", self.call_type.name()),
            other => other.name().to_string(),
        }
    }

    /// The record as the replay sees it.
    pub fn replay_item(&self) -> ReplayItem<'_> {
        let kind = match self.item_type {
            ItemType::StateMachineStart => ReplayKind::Start,
            ItemType::Call => ReplayKind::Call(self.call_type),
            ItemType::Return => ReplayKind::Return(self.call_type),
            ItemType::Concurrency => ReplayKind::Concurrency,
        };
        ReplayItem {
            id: RecordId(self.id),
            kind,
            path: &self.path,
            activation: self.activation,
            scope: self.scope,
            changes: &self.changes,
        }
    }

    /// The scoped data this record wrote, by entry name (the port id where no name is known).
    pub fn named_changes(&self) -> Vec<(String, &Value)> {
        self.changes
            .iter()
            .zip(&self.change_names)
            .map(|(c, n)| {
                let name = n.clone().unwrap_or_else(|| format!("{}/{}", c.key.0, c.key.1));
                (name, &c.new.value)
            })
            .collect()
    }
}

/// A scoped-data entry in the file.
#[derive(Serialize, Deserialize)]
struct EntryJson {
    value: Value,
    seq: u64,
    writer: String,
}

/// One scoped-data change in the file: the key, its name, the new entry and the one it replaced.
#[derive(Serialize, Deserialize)]
struct ChangeJson {
    owner: String,
    port: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    value: Value,
    seq: u64,
    writer: String,
    #[serde(default)]
    old: Option<EntryJson>,
}

fn entry_json(e: &ScopedEntry) -> EntryJson {
    EntryJson { value: e.value.clone(), seq: e.seq, writer: e.writer.to_string() }
}

/// Data in the file: `[[name, value], …]`, which keeps port order.
pub(crate) fn encode_data(data: &[(String, Value)]) -> String {
    serde_json::to_string(data).unwrap_or_else(|_| "[]".into())
}

pub(crate) fn decode_data(text: &str) -> Result<Vec<(String, Value)>, String> {
    serde_json::from_str(text).map_err(|e| format!("bad data {e}"))
}

pub(crate) fn encode_changes(changes: &[ScopedChange], names: &[Option<String>]) -> String {
    let rows: Vec<ChangeJson> = changes
        .iter()
        .zip(names)
        .map(|(c, name)| ChangeJson {
            owner: c.key.0.to_string(),
            port: c.key.1.0,
            name: name.clone(),
            value: c.new.value.clone(),
            seq: c.new.seq,
            writer: c.new.writer.to_string(),
            old: c.old.as_ref().map(entry_json),
        })
        .collect();
    serde_json::to_string(&rows).unwrap_or_else(|_| "[]".into())
}

type DecodedChanges = (Vec<ScopedChange>, Vec<Option<String>>);

pub(crate) fn decode_changes(text: &str) -> Result<DecodedChanges, String> {
    let rows: Vec<ChangeJson> = serde_json::from_str(text).map_err(|e| format!("bad scoped data changes {e}"))?;
    let entry = |e: EntryJson| ScopedEntry { value: e.value, seq: e.seq, writer: StateId::new(e.writer) };
    Ok(rows
        .into_iter()
        .map(|r| {
            let change = ScopedChange {
                key: (StateId::new(&r.owner), DataPortId(r.port)),
                old: r.old.map(entry),
                new: ScopedEntry { value: r.value, seq: r.seq, writer: StateId::new(r.writer) },
            };
            (change, r.name)
        })
        .unzip())
}

/// Turns engine records into file records. Keeps what later records need: the path by names of every
/// state seen, and the running containers (to name their scoped-data entries).
#[derive(Default)]
pub(crate) struct Encoder {
    names: FxHashMap<StatePath, String>,
    containers: FxHashMap<u64, Arc<State>>,
}

/// The name of scoped-data entry `(owner, port)` of `container`: its scoped variable or input (owner =
/// the container), or `<child name>.<output name>` for the output of a child.
fn entry_name(container: &State, owner: &StateId, port: DataPortId) -> Option<String> {
    if *owner == container.id {
        let scoped = container.scoped_variables().and_then(|s| s.get(&port));
        return scoped.or_else(|| container.input_data_ports.get(&port)).map(|p| p.name.clone());
    }
    let child = container.child(owner)?;
    child.output_data_ports.get(&port).map(|p| format!("{}.{}", child.name, p.name))
}

impl Encoder {
    pub fn encode(&mut self, run: u64, r: &Record) -> HistoryRecord {
        let (item_type, call_type) = match &r.kind {
            RecordKind::Start => (ItemType::StateMachineStart, CallType::Execute),
            RecordKind::Call(c) => (ItemType::Call, *c),
            RecordKind::Return(c, _) => (ItemType::Return, *c),
            RecordKind::Concurrency(_) => (ItemType::Concurrency, CallType::Container),
        };
        let start = item_type == ItemType::StateMachineStart;
        let path_by_name = if start {
            String::new()
        } else {
            match self.names.get(&*r.path) {
                Some(n) => n.clone(),
                None => {
                    let parent = r.path.parent().and_then(|p| self.names.get(&p));
                    let n = match parent {
                        Some(p) => format!("{p}/{}", r.state.name),
                        None => r.state.name.clone(),
                    };
                    self.names.insert((*r.path).clone(), n.clone());
                    n
                }
            }
        };
        match &r.kind {
            RecordKind::Call(CallType::Container) => {
                self.containers.insert(r.activation, r.state.clone());
            }
            RecordKind::Return(CallType::Container, _) => {
                self.containers.remove(&r.activation);
            }
            _ => {}
        }
        let data = match &r.kind {
            RecordKind::Call(_) => r.data.named_inputs(&r.state),
            RecordKind::Return(..) => r.data.named_outputs(&r.state),
            _ => Vec::new(),
        };
        let container = self.containers.get(&r.scope);
        let change_names = r.changes.iter().map(|c| container.and_then(|s| entry_name(s, &c.key.0, c.key.1))).collect();
        HistoryRecord {
            run,
            id: r.id.0,
            prev: r.prev.map(|p| p.0),
            item_type,
            call_type,
            // RAFCON compat (spec 5.13): the start record has an empty path and names of its own.
            path: if start { StatePath::default() } else { (*r.path).clone() },
            path_by_name,
            state_name: if start { "StateMachineStartItem".into() } else { r.state.name.clone() },
            state_type: if start { "StateMachine".into() } else { r.state.state_type().class_name().into() },
            activation: r.activation,
            timestamp: r.time,
            data,
            outcome: r.outcome().map(|o| (o.id.0, o.name)),
            scope: r.scope,
            changes: r.changes.clone(),
            change_names,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_and_scoped_changes_survive_the_file_encoding() {
        let data = vec![("b".to_string(), Value::Tuple(vec![Value::Int(1)])), ("a".to_string(), Value::None)];
        assert_eq!(decode_data(&encode_data(&data)).unwrap(), data, "port order and tuples are kept");
        let a = StateId::new("A");
        let old = ScopedEntry { value: Value::Int(1), seq: 1, writer: a.clone() };
        let change = ScopedChange {
            key: (a.clone(), DataPortId(3)),
            old: Some(old),
            new: ScopedEntry { value: Value::str("x"), seq: 2, writer: a },
        };
        let names = vec![Some("count".to_string())];
        let (changes, back) = decode_changes(&encode_changes(std::slice::from_ref(&change), &names)).unwrap();
        assert_eq!(changes, [change]);
        assert_eq!(back, names);
        assert!(decode_changes("{").is_err());
    }
}
