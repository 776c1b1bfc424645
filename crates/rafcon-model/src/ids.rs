//! Identifier newtypes (RAFCON spec 1.9) and state paths (spec 1.2).

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::sync::Arc;

/// Identifies a state among its siblings. Generated ids are six upper-case letters; loaded ids are kept
/// verbatim (any string occurs in real machines). Cheap to clone: paths and events carry many of them.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(Arc<str>);

impl StateId {
    /// The fixed id of a barrier concurrency state's decider child.
    pub const DECIDER: &'static str = "unique_decider_state_id";

    pub fn new(id: impl AsRef<str>) -> Self {
        StateId(Arc::from(id.as_ref()))
    }

    pub fn decider() -> Self {
        StateId::new(Self::DECIDER)
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    pub fn is_decider(&self) -> bool {
        &*self.0 == Self::DECIDER
    }

    /// Six random letters `A–Z`, as RAFCON generates them.
    pub fn random() -> Self {
        let mut s = String::with_capacity(6);
        for _ in 0..6 {
            s.push(fastrand::char('A'..='Z'));
        }
        StateId::new(s)
    }
}

impl fmt::Debug for StateId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", &*self.0)
    }
}

impl fmt::Display for StateId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<&str> for StateId {
    fn from(s: &str) -> Self {
        StateId::new(s)
    }
}

impl Serialize for StateId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

impl<'de> Deserialize<'de> for StateId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Ok(StateId::new(s))
    }
}

/// Reads an integer id from a JSON number or a string holding one.
struct IdVisitor;

impl serde::de::Visitor<'_> for IdVisitor {
    type Value = i64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an integer id (or a string holding one)")
    }

    fn visit_i64<E>(self, v: i64) -> Result<i64, E> {
        Ok(v)
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<i64, E> {
        i64::try_from(v).map_err(|_| E::custom(format!("id {v} is too large")))
    }

    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<i64, E> {
        v.trim().parse().map_err(|_| E::custom(format!("{v:?} is not an integer id")))
    }
}

macro_rules! int_id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
        #[serde(transparent)]
        #[cfg_attr(feature = "ts", derive(ts_rs::TS))]
        pub struct $name(pub i64);

        // Also from strings: ids are the keys of JSON objects (`"outcomes": {"-1": …}`), and a key read
        // from a parsed JSON value arrives as a string.
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_any(IdVisitor).map($name)
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.0)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.0)
            }
        }

        impl From<$name> for i64 {
            fn from(id: $name) -> i64 {
                id.0
            }
        }

        impl From<i64> for $name {
            fn from(id: i64) -> $name {
                $name(id)
            }
        }
    };
}

int_id!(
    /// Outcome id, unique per state. `-1` is `aborted`, `-2` is `preempted`.
    OutcomeId
);
int_id!(
    /// Data port or scoped variable id, unique across all ports of one state.
    DataPortId
);
int_id!(
    /// Transition id, unique within its container.
    TransitionId
);
int_id!(
    /// Data flow id, unique within its container.
    DataFlowId
);

impl OutcomeId {
    pub const ABORTED: OutcomeId = OutcomeId(-1);
    pub const PREEMPTED: OutcomeId = OutcomeId(-2);
    pub const SUCCESS: OutcomeId = OutcomeId(0);

    /// `aborted` and `preempted`: always present, never removable, propagate upwards when unconnected.
    pub fn is_reserved(self) -> bool {
        self.0 == -1 || self.0 == -2
    }
}

/// The ids from the root down to a state, joined with `/` when printed (`GLSUJY/SMCOIB/YSBJGK`).
/// A state inside a library appears under both the library state's id and the library root's id.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct StatePath(pub Vec<StateId>);

impl StatePath {
    pub fn root(id: StateId) -> Self {
        StatePath(vec![id])
    }

    /// Parses `A/B/C`. Empty components are rejected.
    pub fn parse(s: &str) -> Option<Self> {
        let s = s.trim();
        if s.is_empty() {
            return None;
        }
        let mut ids = Vec::new();
        for part in s.split('/') {
            if part.is_empty() {
                return None;
            }
            ids.push(StateId::new(part));
        }
        Some(StatePath(ids))
    }

    pub fn child(&self, id: &StateId) -> StatePath {
        let mut v = Vec::with_capacity(self.0.len() + 1);
        v.extend_from_slice(&self.0);
        v.push(id.clone());
        StatePath(v)
    }

    pub fn parent(&self) -> Option<StatePath> {
        if self.0.len() <= 1 { None } else { Some(StatePath(self.0[..self.0.len() - 1].to_vec())) }
    }

    pub fn last(&self) -> Option<&StateId> {
        self.0.last()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn ids(&self) -> &[StateId] {
        &self.0
    }

    /// True if `self` is `other` or one of its ancestors.
    pub fn is_prefix_of(&self, other: &StatePath) -> bool {
        other.0.len() >= self.0.len() && other.0[..self.0.len()] == self.0[..]
    }
}

impl fmt::Display for StatePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, id) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("/")?;
            }
            f.write_str(id.as_str())?;
        }
        Ok(())
    }
}

impl fmt::Debug for StatePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "StatePath({self})")
    }
}

impl Serialize for StatePath {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for StatePath {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        StatePath::parse(&s).ok_or_else(|| serde::de::Error::custom(format!("invalid state path {s:?}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_print_and_parse_as_rafcon_writes_them() {
        let p = StatePath::parse("GLSUJY/SMCOIB/YSBJGK").unwrap();
        assert_eq!(p.len(), 3);
        assert_eq!(p.to_string(), "GLSUJY/SMCOIB/YSBJGK");
        assert_eq!(p.parent().unwrap().to_string(), "GLSUJY/SMCOIB");
        assert!(p.parent().unwrap().is_prefix_of(&p));
        assert!(!p.is_prefix_of(&p.parent().unwrap()));
        assert!(StatePath::parse("A//B").is_none());
        assert!(StatePath::parse("").is_none());
    }

    #[test]
    fn integer_ids_read_from_numbers_and_from_object_keys() {
        let m: std::collections::BTreeMap<OutcomeId, String> =
            serde_json::from_value(serde_json::json!({"-1": "aborted", "0": "success"})).unwrap();
        assert_eq!(m.keys().copied().collect::<Vec<_>>(), [OutcomeId(-1), OutcomeId(0)]);
        let id: DataPortId = serde_json::from_value(serde_json::json!(7)).unwrap();
        assert_eq!(id, DataPortId(7));
        assert!(serde_json::from_value::<DataPortId>(serde_json::json!("x")).is_err());
        assert!(serde_json::from_value::<DataPortId>(serde_json::json!(1.5)).is_err());
    }

    #[test]
    fn generated_state_ids_are_six_capital_letters() {
        let id = StateId::random();
        assert_eq!(id.as_str().len(), 6);
        assert!(id.as_str().chars().all(|c| c.is_ascii_uppercase()));
    }
}
