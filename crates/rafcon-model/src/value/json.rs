//! A JSON tree that keeps what Python's `json` keeps (int vs float, big ints, NaN, key order) and the
//! jsonconversion encoding of [`Value`]s into it (spec 2.3).

use super::data_type::DataType;
use super::dynamic::{Dict, Key, Numbers, ObjectValue, Value, parse_python_int};
use super::list_builder::ListItem;
use std::sync::Arc;

/// A parsed JSON document. Object entries keep their order; writers emit them in that order, so the
/// producer is responsible for sorting (see [`Value::to_json`] and the format crate's object builders).
#[derive(Clone, Debug, PartialEq)]
pub enum Json {
    Null,
    Bool(bool),
    Int(i64),
    /// An integer literal beyond `i64`, as written.
    BigInt(String),
    Float(f64),
    Str(String),
    Array(Vec<Json>),
    /// A long array of numbers, stored packed (what the parser makes of a list of millions of ints).
    Numbers(Box<Numbers>),
    Object(Vec<(String, Json)>),
}

pub const QUALNAME: &str = "__jsonqualname__";
pub const TYPE_TAG: &str = "__type__";
const TUPLE: &str = "__builtin__.tuple";
const SET: &str = "__builtin__.set";

impl Json {
    /// Looks up a key of an object (the last occurrence wins, as in Python).
    pub fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Object(entries) => entries.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Json::Str(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Json::Int(i) => Some(*i),
            _ => None,
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Json::Null => "null",
            Json::Bool(_) => "a boolean",
            Json::Int(_) | Json::BigInt(_) => "an integer",
            Json::Float(_) => "a float",
            Json::Str(_) => "a string",
            Json::Array(_) | Json::Numbers(_) => "an array",
            Json::Object(_) => "an object",
        }
    }

    /// An object with the entries sorted by key, as `sort_keys=True` writes plain string keys.
    pub fn sorted_object(mut entries: Vec<(String, Json)>) -> Json {
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        Json::Object(entries)
    }
}

impl ListItem for Json {
    fn number(&self) -> Option<Value> {
        match self {
            Json::Int(i) => Some(Value::Int(*i)),
            Json::Float(f) => Some(Value::Float(*f)),
            _ => None,
        }
    }
    fn from_number(v: Value) -> Json {
        match v {
            Value::Float(f) => Json::Float(f),
            v => Json::Int(v.as_i64().unwrap_or_default()),
        }
    }
}

/// Where a JSON document goes, value by value: a tree ([`encode`]) or a file written as it is produced (the
/// format crate's writer), so that saving a huge value needs no copy of it.
pub trait JsonSink {
    fn null(&mut self);
    fn bool(&mut self, b: bool);
    fn int(&mut self, i: i64);
    /// An integer beyond `i64`, as its digits.
    fn big_int(&mut self, digits: &str);
    fn float(&mut self, f: f64);
    fn str(&mut self, s: &str);
    /// An array of `len` items follows, then [`JsonSink::end_array`].
    fn begin_array(&mut self, len: usize);
    fn end_array(&mut self);
    /// An object of `len` entries follows, each a [`JsonSink::key`] and a value, then
    /// [`JsonSink::end_object`].
    fn begin_object(&mut self, len: usize);
    fn key(&mut self, k: &str);
    fn end_object(&mut self);
    /// An array of packed numbers.
    fn numbers(&mut self, n: &Numbers) {
        self.begin_array(n.len());
        match n {
            Numbers::Small(s) => s.iter().for_each(|i| self.int(i64::from(*i))),
            Numbers::Ints(s) => s.iter().for_each(|i| self.int(*i)),
            Numbers::Floats(s) => s.iter().for_each(|f| self.float(*f)),
        }
        self.end_array();
    }
}

/// Emits a JSON tree into a sink.
pub fn emit_json(j: &Json, sink: &mut dyn JsonSink) {
    match j {
        Json::Null => sink.null(),
        Json::Bool(b) => sink.bool(*b),
        Json::Int(i) => sink.int(*i),
        Json::BigInt(s) => sink.big_int(s),
        Json::Float(f) => sink.float(*f),
        Json::Str(s) => sink.str(s),
        Json::Array(items) => {
            sink.begin_array(items.len());
            for v in items {
                emit_json(v, sink);
            }
            sink.end_array();
        }
        Json::Numbers(n) => sink.numbers(n),
        Json::Object(entries) => {
            sink.begin_object(entries.len());
            for (k, v) in entries {
                sink.key(k);
                emit_json(v, sink);
            }
            sink.end_object();
        }
    }
}

/// jsonconversion's encoding of a value.
pub fn encode(v: &Value) -> Json {
    let mut tree = Tree::default();
    encode_into(v, &mut tree);
    tree.done.unwrap_or(Json::Null)
}

/// jsonconversion's encoding of a value, emitted into a sink: tuples and sets tagged, dict keys in
/// RAFCON's order (ints numerically, then strings), object fields sorted.
pub fn encode_into(v: &Value, sink: &mut dyn JsonSink) {
    match v {
        Value::None => sink.null(),
        Value::Bool(b) => sink.bool(*b),
        Value::Int(i) => sink.int(*i),
        Value::BigInt(s) => sink.big_int(s),
        Value::Float(f) => sink.float(*f),
        Value::Str(s) => sink.str(s),
        Value::List(items) => {
            sink.begin_array(items.len());
            for v in items {
                encode_into(v, sink);
            }
            sink.end_array();
        }
        Value::Numbers(n) => sink.numbers(n),
        Value::Tuple(items) => tagged(TUPLE, items, sink),
        Value::Set(items) => tagged(SET, items, sink),
        // The dict's order is RAFCON's order: ints numerically, then strings.
        Value::Dict(d) => {
            sink.begin_object(d.len());
            let mut key = String::new();
            for (k, v) in d.iter() {
                match k {
                    Key::Int(i) => {
                        key.clear();
                        key.push_str(&i.to_string());
                        sink.key(&key);
                    }
                    Key::Str(s) => sink.key(s),
                }
                encode_into(v, sink);
            }
            sink.end_object();
        }
        Value::Type(t) => {
            sink.begin_object(1);
            sink.key(TYPE_TAG);
            sink.str(&t.to_type_string());
            sink.end_object();
        }
        Value::Object(o) => {
            let mut fields: Vec<(&str, Option<&Value>)> =
                o.fields.iter().filter(|(k, _)| k != QUALNAME).map(|(k, v)| (k.as_str(), Some(v))).collect();
            fields.push((QUALNAME, None));
            fields.sort_by(|a, b| a.0.cmp(b.0));
            sink.begin_object(fields.len());
            for (k, v) in fields {
                sink.key(k);
                match v {
                    Some(v) => encode_into(v, sink),
                    None => sink.str(&o.qualname),
                }
            }
            sink.end_object();
        }
        Value::Opaque(o) => match o.0.to_value() {
            Some(plain) => encode_into(&plain, sink),
            None => {
                sink.begin_object(2);
                sink.key(QUALNAME);
                sink.str(&o.0.type_name());
                sink.key("repr");
                sink.str(&o.0.repr());
                sink.end_object();
            }
        },
    }
}

fn tagged(qualname: &str, items: &[Value], sink: &mut dyn JsonSink) {
    sink.begin_object(2);
    sink.key(QUALNAME);
    sink.str(qualname);
    sink.key("items");
    sink.begin_array(items.len());
    for v in items {
        encode_into(v, sink);
    }
    sink.end_array();
    sink.end_object();
}

/// A sink that builds the tree.
#[derive(Default)]
struct Tree {
    open: Vec<(Json, Option<String>)>,
    done: Option<Json>,
}

impl Tree {
    fn put(&mut self, j: Json) {
        match self.open.last_mut() {
            Some((Json::Array(items), _)) => items.push(j),
            Some((Json::Object(entries), key)) => entries.push((key.take().unwrap_or_default(), j)),
            _ => self.done = Some(j),
        }
    }

    fn close(&mut self) {
        if let Some((j, _)) = self.open.pop() {
            self.put(j);
        }
    }
}

impl JsonSink for Tree {
    fn null(&mut self) {
        self.put(Json::Null);
    }
    fn bool(&mut self, b: bool) {
        self.put(Json::Bool(b));
    }
    fn int(&mut self, i: i64) {
        self.put(Json::Int(i));
    }
    fn big_int(&mut self, digits: &str) {
        self.put(Json::BigInt(digits.to_string()));
    }
    fn float(&mut self, f: f64) {
        self.put(Json::Float(f));
    }
    fn str(&mut self, s: &str) {
        self.put(Json::Str(s.to_string()));
    }
    fn begin_array(&mut self, len: usize) {
        self.open.push((Json::Array(Vec::with_capacity(len)), None));
    }
    fn end_array(&mut self) {
        self.close();
    }
    fn begin_object(&mut self, len: usize) {
        self.open.push((Json::Object(Vec::with_capacity(len)), None));
    }
    fn key(&mut self, k: &str) {
        if let Some((_, key)) = self.open.last_mut() {
            *key = Some(k.to_string());
        }
    }
    fn end_object(&mut self) {
        self.close();
    }
    fn numbers(&mut self, n: &Numbers) {
        self.put(Json::Numbers(Box::new(n.clone())));
    }
}

/// jsonconversion's decoding (spec 2.3): `__jsonqualname__` objects, `__type__` objects, else a dict whose
/// int-like keys become ints.
pub fn decode(j: Json) -> Value {
    decode_with(j, Keys::Python)
}

/// [`decode`] for GUI meta data: dict keys stay the strings they were written as. RAFCON's editor keeps them
/// as strings, and so sorts them as strings when it writes them (`outcome_pos`: `"-1"`, `"-2"`, `"0"`).
pub fn decode_meta(j: Json) -> Value {
    decode_with(j, Keys::AsWritten)
}

#[derive(Clone, Copy)]
enum Keys {
    /// Int-like keys become ints (spec 2.3, rule 3).
    Python,
    AsWritten,
}

fn decode_with(j: Json, keys: Keys) -> Value {
    match j {
        Json::Null => Value::None,
        Json::Bool(b) => Value::Bool(b),
        Json::Int(i) => Value::Int(i),
        Json::BigInt(s) => Value::BigInt(Arc::from(s.as_str())),
        Json::Float(f) => Value::Float(f),
        Json::Str(s) => Value::Str(s),
        Json::Array(items) => Value::List(items.into_iter().map(|v| decode_with(v, keys)).collect()),
        Json::Numbers(n) => Value::Numbers(n),
        Json::Object(entries) => decode_object(entries, keys),
    }
}

fn decode_object(entries: Vec<(String, Json)>, keys: Keys) -> Value {
    let qualname = entries.iter().rev().find(|(k, _)| k == QUALNAME).and_then(|(_, v)| v.as_str().map(String::from));
    if let Some(q) = qualname {
        let mut fields: Vec<(String, Value)> = Vec::with_capacity(entries.len());
        for (k, v) in entries {
            if k != QUALNAME {
                fields.retain(|(f, _)| *f != k);
                fields.push((k, decode_with(v, keys)));
            }
        }
        fields.sort_by(|a, b| a.0.cmp(&b.0));
        let short = q.rsplit('.').next().unwrap_or("");
        let builtin = q.starts_with("__builtin__.") || q.starts_with("builtins.");
        if builtin
            && (short == "tuple" || short == "set")
            && fields.len() == 1
            && fields[0].0 == "items"
            && matches!(fields[0].1, Value::List(_) | Value::Numbers(_))
            && let Some((_, list)) = fields.pop()
        {
            let items = match list {
                Value::Numbers(n) => n.to_values(),
                Value::List(items) => items,
                _ => Vec::new(),
            };
            return if short == "tuple" { Value::Tuple(items) } else { Value::Set(items) };
        }
        return Value::Object(Box::new(ObjectValue { qualname: q, fields }));
    }
    if entries.len() == 1
        && entries[0].0 == TYPE_TAG
        && let Json::Str(s) = &entries[0].1
    {
        return Value::Type(DataType::from_type_string(s));
    }
    let d: Vec<(Key, Value)> = entries
        .into_iter()
        .map(|(k, v)| {
            let key = match (keys, parse_python_int(&k)) {
                (Keys::Python, Some(i)) => Key::Int(i),
                _ => Key::Str(k),
            };
            (key, decode_with(v, keys))
        })
        .collect();
    Value::Dict(Dict::from_entries(d))
}

impl serde::Serialize for Json {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{SerializeMap, SerializeSeq};
        match self {
            Json::Null => s.serialize_unit(),
            Json::Bool(b) => s.serialize_bool(*b),
            Json::Int(i) => s.serialize_i64(*i),
            Json::BigInt(digits) => match digits.parse::<f64>() {
                Ok(f) => s.serialize_f64(f),
                Err(_) => s.serialize_str(digits),
            },
            // JSON has no NaN/Infinity: the wire carries them as strings.
            Json::Float(f) if !f.is_finite() => s.serialize_str(&super::repr::float_repr(*f)),
            Json::Float(f) => s.serialize_f64(*f),
            Json::Str(v) => s.serialize_str(v),
            Json::Array(items) => {
                let mut seq = s.serialize_seq(Some(items.len()))?;
                for i in items {
                    seq.serialize_element(i)?;
                }
                seq.end()
            }
            Json::Numbers(n) => {
                let mut seq = s.serialize_seq(Some(n.len()))?;
                for v in n.iter() {
                    seq.serialize_element(&encode(&v))?;
                }
                seq.end()
            }
            Json::Object(entries) => {
                let mut map = s.serialize_map(Some(entries.len()))?;
                for (k, v) in entries {
                    map.serialize_entry(k, v)?;
                }
                map.end()
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for Json {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(JsonVisitor)
    }
}

struct JsonVisitor;

impl<'de> serde::de::Visitor<'de> for JsonVisitor {
    type Value = Json;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_unit<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }
    fn visit_none<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Json, D::Error> {
        serde::Deserialize::deserialize(d)
    }
    fn visit_bool<E>(self, b: bool) -> Result<Json, E> {
        Ok(Json::Bool(b))
    }
    fn visit_i64<E>(self, i: i64) -> Result<Json, E> {
        Ok(Json::Int(i))
    }
    fn visit_u64<E>(self, u: u64) -> Result<Json, E> {
        Ok(i64::try_from(u).map(Json::Int).unwrap_or_else(|_| Json::BigInt(u.to_string())))
    }
    fn visit_f64<E>(self, f: f64) -> Result<Json, E> {
        Ok(Json::Float(f))
    }
    fn visit_str<E>(self, s: &str) -> Result<Json, E> {
        Ok(Json::Str(s.to_string()))
    }
    fn visit_string<E>(self, s: String) -> Result<Json, E> {
        Ok(Json::Str(s))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Json, A::Error> {
        let mut items = Vec::new();
        while let Some(v) = seq.next_element()? {
            items.push(v);
        }
        Ok(Json::Array(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Json, A::Error> {
        let mut entries = Vec::new();
        while let Some((k, v)) = map.next_entry::<String, Json>()? {
            entries.push((k, v));
        }
        Ok(Json::Object(entries))
    }
}

impl Value {
    /// The jsonconversion encoding of the value (tuples and types tagged, keys sorted as RAFCON writes them).
    pub fn to_json(&self) -> Json {
        encode(self)
    }

    /// The same encoding, emitted into a sink (written to a file without building the tree).
    pub fn encode_into(&self, sink: &mut dyn JsonSink) {
        encode_into(self, sink)
    }

    /// Decodes a jsonconversion tree (spec 2.3: tags resolved, int-like keys turned into ints).
    pub fn from_json(j: Json) -> Value {
        decode(j)
    }

    /// Decodes GUI meta data (`meta_data.json`, `sm_meta_data.json`): tags resolved, keys kept as written, so
    /// that unchanged meta data is written back byte for byte.
    pub fn from_meta_json(j: Json) -> Value {
        decode_meta(j)
    }
}

impl serde::Serialize for Value {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_json().serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Value {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Value::from_json(Json::deserialize(d)?))
    }
}

/// Deserialises a meta data field as [`Value::from_meta_json`] decodes it (`#[serde(deserialize_with)]`).
pub fn deserialize_meta<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Value, D::Error> {
    use serde::Deserialize;
    Ok(Value::from_meta_json(Json::deserialize(d)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tuples_sets_and_types_round_trip_through_their_tags() {
        let v = Value::Tuple(vec![Value::Int(1), Value::Float(2.5)]);
        let j = v.to_json();
        assert_eq!(j.get(QUALNAME), Some(&Json::Str("__builtin__.tuple".into())));
        assert_eq!(Value::from_json(j), v);
        let t = Value::Type(DataType::new("int"));
        assert_eq!(Value::from_json(t.to_json()), t);
        let s = Value::Set(vec![Value::str("a")]);
        assert_eq!(Value::from_json(s.to_json()), s);
    }

    #[test]
    fn int_like_keys_become_ints_also_in_user_data() {
        let j = Json::Object(vec![("1".into(), Json::Str("a".into())), ("b".into(), Json::Null)]);
        let v = Value::from_json(j);
        let d = v.as_dict().unwrap();
        assert_eq!(d.get(&Key::Int(1)), Some(&Value::str("a")));
        assert!(d.contains_key(&Key::Str("b".into())));
    }

    #[test]
    fn unknown_qualnames_are_kept_as_objects() {
        let j = Json::Object(vec![
            (QUALNAME.into(), Json::Str("numpy.ndarray".into())),
            ("items".into(), Json::Array(vec![Json::Int(1)])),
        ]);
        let v = Value::from_json(j.clone());
        assert!(matches!(&v, Value::Object(o) if o.qualname == "numpy.ndarray"));
        assert_eq!(v.to_json(), j);
    }
}
