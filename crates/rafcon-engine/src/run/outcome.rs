//! Which outcome a state leaves by: an outcome id as RAFCON names it, a returned value as RAFCON maps it.

use rafcon_model::{Outcome, OutcomeId, State, Value};

pub(crate) fn outcome_of(state: &State, id: OutcomeId) -> Outcome {
    state.outcomes.get(&id).cloned().unwrap_or_else(|| Outcome {
        id,
        name: match id.0 {
            -1 => "aborted".into(),
            -2 => "preempted".into(),
            _ => format!("outcome {id}"),
        },
    })
}

/// RAFCON compat (spec 4.3): the returned value selects an outcome by id first (Python equality, so
/// `True` is 1 and `1.0` is 1), then by name.
pub fn outcome_for_value(state: &State, v: &Value) -> Option<OutcomeId> {
    let as_id = match v {
        Value::Int(i) => Some(*i),
        Value::Bool(b) => Some(*b as i64),
        Value::Float(f) if f.fract() == 0.0 && f.is_finite() => Some(*f as i64),
        _ => None,
    };
    if let Some(i) = as_id
        && state.outcomes.contains_key(&OutcomeId(i))
    {
        return Some(OutcomeId(i));
    }
    match v {
        Value::Str(s) => state.outcome_by_name(s).map(|o| o.id),
        _ => None,
    }
}
