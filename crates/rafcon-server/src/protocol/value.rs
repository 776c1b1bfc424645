//! How values and runs are written in the protocol: the one encoding of values ([`value_json`]), named
//! values ([`values`]) and run ids ([`run_id`]).

use rafcon_model::Value;
use serde_json::Value as J;

/// Named values (a state's inputs or outputs, the global variables), by name.
pub type Values = std::collections::BTreeMap<String, Value>;

/// A value as the protocol carries it: RAFCON's JSON conventions (docs/protocol.md section 3: tuples and
/// types as `__jsonqualname__`/`__type__` objects, Python objects without a JSON form as their `repr`,
/// `NaN`/`Infinity` as strings). Every value the server or the debugger sends is written by this function
/// (or by `Value`'s `Serialize`, which is the same).
pub fn value_json(v: &Value) -> J {
    serde_json::to_value(v).unwrap_or(J::Null)
}

/// Named values (port values, global variables) as the protocol carries them, by name.
pub fn values(named: impl IntoIterator<Item = (String, Value)>) -> Values {
    named.into_iter().collect()
}

/// The protocol's name of a run (`r1`, `r2`, … per engine).
pub fn run_id(run: rafcon_engine::RunId) -> String {
    format!("r{}", run.0)
}
