//! The scoped data table of one container run (spec 5.4): the newest value written to each port, with
//! the order of writes, so that fan-in resolves to the most recently produced value.

use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{DataPortId, StateId, Value};

/// Entry key: the port's owner (a child or the container itself) and the port id (RAFCON:
/// `str(port id) + state id`).
pub type ScopedKey = (StateId, DataPortId);

/// One entry of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct ScopedEntry {
    pub value: Value,
    /// Write order within the container run. RAFCON keeps a microsecond timestamp; an order number never
    /// ties (see docs/compatibility.md).
    pub seq: u64,
    /// The state whose port wrote the value.
    pub writer: StateId,
}

/// One write, with the entry it replaced: enough to restore the table at any history record, forward or
/// backward, without copying the table.
#[derive(Clone, Debug, PartialEq)]
pub struct ScopedChange {
    pub key: ScopedKey,
    pub old: Option<ScopedEntry>,
    pub new: ScopedEntry,
}

/// The table.
#[derive(Clone, Debug, Default)]
pub struct ScopedData {
    entries: FxHashMap<ScopedKey, ScopedEntry>,
    next_seq: u64,
}

impl ScopedData {
    pub fn new() -> ScopedData {
        ScopedData::default()
    }

    /// A table for about `entries` writes (containers with thousands of children grow it once).
    pub fn with_capacity(entries: usize) -> ScopedData {
        let mut t = ScopedData::default();
        t.entries.reserve(entries);
        t
    }

    /// Writes `value` under `key`; the change is recorded in `delta` if given.
    pub fn write(&mut self, key: ScopedKey, value: Value, writer: &StateId, delta: Option<&mut Vec<ScopedChange>>) {
        self.next_seq += 1;
        let new = ScopedEntry { value, seq: self.next_seq, writer: writer.clone() };
        match delta {
            Some(d) => {
                let old = self.entries.insert(key.clone(), new.clone());
                d.push(ScopedChange { key, old, new });
            }
            None => {
                self.entries.insert(key, new);
            }
        }
    }

    pub fn get(&self, key: &ScopedKey) -> Option<&ScopedEntry> {
        self.entries.get(key)
    }

    /// Looks up without building a key.
    pub fn get_port(&self, state: &StateId, port: DataPortId) -> Option<&ScopedEntry> {
        // A tuple key of borrowed parts cannot be looked up in a map of owned keys; cloning the id is one
        // reference count.
        self.entries.get(&(state.clone(), port))
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Applies recorded changes forward.
    pub fn apply(&mut self, changes: &[ScopedChange]) {
        for c in changes {
            self.next_seq = self.next_seq.max(c.new.seq);
            self.entries.insert(c.key.clone(), c.new.clone());
        }
    }

    /// Undoes recorded changes (given in the order they were made).
    pub fn revert(&mut self, changes: &[ScopedChange]) {
        for c in changes.iter().rev() {
            match &c.old {
                Some(old) => {
                    self.entries.insert(c.key.clone(), old.clone());
                }
                None => {
                    self.entries.remove(&c.key);
                }
            }
        }
    }

    /// Entries sorted by key, for display and comparison.
    pub fn entries(&self) -> Vec<(ScopedKey, ScopedEntry)> {
        let mut v: Vec<_> = self.entries.iter().map(|(k, e)| (k.clone(), e.clone())).collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }
}

/// RAFCON compat (spec 5.4, verified 2.5.2): the value several data flows offer one port. The sources are
/// scanned in data-flow-key order, and a later one replaces the candidate when it is newer **or when the
/// candidate's value is `None`** — so with an older `5` and a newer `None`, the order of the flows decides.
pub fn fan_in<'a>(sources: impl IntoIterator<Item = &'a ScopedEntry>) -> Option<&'a ScopedEntry> {
    let mut candidate: Option<&ScopedEntry> = None;
    for e in sources {
        match candidate {
            Some(c) if !c.value.is_none() && e.seq <= c.seq => {}
            _ => candidate = Some(e),
        }
    }
    candidate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_changes_restore_the_table_forward_and_backward() {
        let a = StateId::new("A");
        let mut t = ScopedData::new();
        let mut d1 = Vec::new();
        t.write((a.clone(), DataPortId(0)), Value::Int(1), &a, Some(&mut d1));
        let after_first = t.entries();
        let mut d2 = Vec::new();
        t.write((a.clone(), DataPortId(0)), Value::Int(2), &a, Some(&mut d2));
        t.write((a.clone(), DataPortId(1)), Value::Int(3), &a, Some(&mut d2));
        let after_second = t.entries();
        t.revert(&d2);
        assert_eq!(t.entries(), after_first);
        t.revert(&d1);
        assert!(t.is_empty());
        let mut fresh = ScopedData::new();
        fresh.apply(&d1);
        fresh.apply(&d2);
        assert_eq!(fresh.entries(), after_second);
    }

    fn entry(value: Value, seq: u64) -> ScopedEntry {
        ScopedEntry { value, seq, writer: StateId::new("W") }
    }

    #[test]
    fn fan_in_takes_the_newest_value_unless_the_candidate_is_none() {
        let (old5, new7) = (entry(Value::Int(5), 1), entry(Value::Int(7), 2));
        assert_eq!(fan_in([&old5, &new7]).map(|e| &e.value), Some(&Value::Int(7)));
        assert_eq!(fan_in([&new7, &old5]).map(|e| &e.value), Some(&Value::Int(7)));
        let new_none = entry(Value::None, 3);
        // The newer None listed first is replaced by the older 5; listed after it, it wins.
        assert_eq!(fan_in([&new_none, &old5]).map(|e| &e.value), Some(&Value::Int(5)));
        assert_eq!(fan_in([&old5, &new_none]).map(|e| &e.value), Some(&Value::None));
        // After a None candidate was replaced, the time compared against is the replacement's.
        assert_eq!(fan_in([&new_none, &old5, &new7]).map(|e| &e.value), Some(&Value::Int(7)));
        assert!(fan_in([]).is_none());
    }
}
