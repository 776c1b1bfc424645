//! A container's scoped data as RAFCON's Python shows it (`state.scoped_data`, the `scoped_data` of history
//! items): the entries in the order their keys were first written, each knowing whether it is a scoped
//! variable's default (whose `value_type` is the variable's type, not the value's).

use rafcon_engine::{ScopedChange, ScopedEntry, ScopedKey};
use rafcon_model::State;
use rafcon_model::fxhash::FxHashMap;

/// The table rebuilt from the engine's recorded writes.
#[derive(Clone, Debug, Default)]
pub struct OrderedScoped {
    order: Vec<ScopedKey>,
    entries: FxHashMap<ScopedKey, (ScopedEntry, bool)>,
}

impl OrderedScoped {
    /// Applies the writes of one record of `container`'s run. `setup`: its own `Call CONTAINER` record,
    /// where the first write of a scoped variable is its default (spec 5.4: defaults, then inputs, then
    /// inputs forwarded to scoped variables).
    pub fn apply(&mut self, container: &State, setup: bool, changes: &[ScopedChange]) {
        for c in changes {
            let first = !self.entries.contains_key(&c.key);
            let default = setup
                && first
                && c.key.0 == container.id
                && container.scoped_variables().is_some_and(|v| v.contains_key(&c.key.1));
            if first {
                self.order.push(c.key.clone());
            }
            self.entries.insert(c.key.clone(), (c.new.clone(), default));
        }
    }

    /// Builds the table from writes as `History::scoped_writes` gives them.
    pub fn from_writes(container: &State, writes: &[(bool, ScopedChange)]) -> OrderedScoped {
        let mut t = OrderedScoped::default();
        for (setup, c) in writes {
            t.apply(container, *setup, std::slice::from_ref(c));
        }
        t
    }

    /// The entries in the order of their first write: key, entry, whether it is a default.
    pub fn entries(&self) -> impl Iterator<Item = (&ScopedKey, &ScopedEntry, bool)> {
        self.order.iter().filter_map(|k| self.entries.get(k).map(|(e, d)| (k, e, *d)))
    }
}
