//! Dynamic values with Python's distinctions (int vs float, int dict keys, tuples, None) and port data types.
//!
//! RAFCON's values are Python values. Defaults, runtime values, semantic data and GUI meta data are kept as
//! [`Value`]s; Python objects that have no such form travel through the engine as [`Opaque`] handles.

mod json;
mod literal;
mod numbers;
mod repr;

pub use json::{Json, JsonSink, emit_json};
pub use literal::{convert_default, literal_eval, parse_python_int};
pub use numbers::{ListBuilder, ListItem, Numbers, PACKED_MIN};
pub use repr::float_repr;

use std::any::Any;
use std::fmt;
use std::sync::Arc;

/// A dictionary key. jsonconversion turns every key that parses as an integer into an int, so both occur.
/// Ordering: ints (numerically) before strings (by code point), the order RAFCON writes keys in.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Key {
    Int(i64),
    Str(String),
}

impl Key {
    /// The key as it appears in a JSON file.
    pub fn to_json_key(&self) -> String {
        match self {
            Key::Int(i) => i.to_string(),
            Key::Str(s) => s.clone(),
        }
    }

    /// RAFCON compat (spec 2.3): a JSON key that parses as a Python `int` becomes an int.
    pub fn from_json_key(s: &str) -> Key {
        match parse_python_int(s) {
            Some(i) => Key::Int(i),
            None => Key::Str(s.to_string()),
        }
    }
}

impl From<&str> for Key {
    fn from(s: &str) -> Self {
        Key::Str(s.to_string())
    }
}

impl From<i64> for Key {
    fn from(i: i64) -> Self {
        Key::Int(i)
    }
}

/// A Python object without a plain-data form (a numpy array, an instance of a user class), owned by a script
/// host. The model only moves it around; it is rendered for display through [`OpaqueObject::repr`].
pub trait OpaqueObject: Send + Sync + fmt::Debug {
    /// Dotted Python type name, e.g. `numpy.ndarray`.
    fn type_name(&self) -> String;
    /// Python `repr()` of the object.
    fn repr(&self) -> String;
    /// The object as plain data, if it has such a form (used for JSON output).
    fn to_value(&self) -> Option<Value>;
    fn as_any(&self) -> &dyn Any;
}

/// Shared handle to an [`OpaqueObject`]. Equality is identity.
#[derive(Clone, Debug)]
pub struct Opaque(pub Arc<dyn OpaqueObject>);

impl PartialEq for Opaque {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// A dict in RAFCON's key order (ints numerically, then strings): a sorted vector, because the dicts of
/// meta and semantic data are many and small.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dict(Vec<(Key, Value)>);

impl Dict {
    pub fn new() -> Dict {
        Dict(Vec::new())
    }

    /// From entries in any order; for a repeated key the last entry wins, as in Python.
    pub fn from_entries(mut entries: Vec<(Key, Value)>) -> Dict {
        let sorted = entries.windows(2).all(|w| w[0].0 < w[1].0);
        if !sorted {
            // Stable sort keeps file order among equal keys; then keep the last of each run.
            entries.sort_by(|a, b| a.0.cmp(&b.0));
            let mut out: Vec<(Key, Value)> = Vec::with_capacity(entries.len());
            for e in entries {
                match out.last_mut() {
                    Some(last) if last.0 == e.0 => *last = e,
                    _ => out.push(e),
                }
            }
            entries = out;
        }
        Dict(entries)
    }

    pub fn insert(&mut self, key: Key, value: Value) -> Option<Value> {
        match self.0.binary_search_by(|(k, _)| k.cmp(&key)) {
            Ok(i) => Some(std::mem::replace(&mut self.0[i].1, value)),
            Err(i) => {
                self.0.insert(i, (key, value));
                None
            }
        }
    }

    pub fn get(&self, key: &Key) -> Option<&Value> {
        self.0.binary_search_by(|(k, _)| k.cmp(key)).ok().map(|i| &self.0[i].1)
    }

    /// Looks up a string key.
    pub fn get_str(&self, key: &str) -> Option<&Value> {
        self.0.iter().find(|(k, _)| matches!(k, Key::Str(s) if s == key)).map(|(_, v)| v)
    }

    pub fn remove(&mut self, key: &Key) -> Option<Value> {
        self.0.binary_search_by(|(k, _)| k.cmp(key)).ok().map(|i| self.0.remove(i).1)
    }

    pub fn contains_key(&self, key: &Key) -> bool {
        self.get(key).is_some()
    }

    pub fn iter(&self) -> impl Iterator<Item = (&Key, &Value)> {
        self.0.iter().map(|(k, v)| (k, v))
    }

    pub fn keys(&self) -> impl Iterator<Item = &Key> {
        self.0.iter().map(|(k, _)| k)
    }

    pub fn values(&self) -> impl Iterator<Item = &Value> {
        self.0.iter().map(|(_, v)| v)
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn into_entries(self) -> Vec<(Key, Value)> {
        self.0
    }
}

impl FromIterator<(Key, Value)> for Dict {
    fn from_iter<I: IntoIterator<Item = (Key, Value)>>(iter: I) -> Dict {
        Dict::from_entries(iter.into_iter().collect())
    }
}

/// An object tagged with a `__jsonqualname__` that is not a tuple or set: its class and fields (sorted).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectValue {
    pub qualname: String,
    pub fields: Vec<(String, Value)>,
}

/// A Python value.
#[derive(Clone, Debug, Default)]
pub enum Value {
    #[default]
    None,
    Bool(bool),
    Int(i64),
    /// An int beyond `i64`, kept as its decimal digits.
    BigInt(Arc<str>),
    Float(f64),
    Str(String),
    List(Vec<Value>),
    /// A long list of numbers, stored packed (see [`Numbers`]): also a Python `list`.
    Numbers(Box<Numbers>),
    Tuple(Vec<Value>),
    Set(Vec<Value>),
    Dict(Dict),
    /// A Python type object (`{"__type__": "__builtin__.int"}` in a value position).
    Type(DataType),
    /// Another jsonconversion-encoded object (`__jsonqualname__` + fields), e.g. `numpy.ndarray` with `items`.
    Object(Box<ObjectValue>),
    /// A runtime-only object of a script host.
    Opaque(Opaque),
}

impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        use Value::*;
        match (self, other) {
            (None, None) => true,
            (Bool(a), Bool(b)) => a == b,
            (Int(a), Int(b)) => a == b,
            (BigInt(a), BigInt(b)) => a == b,
            // Bitwise, so that NaN == NaN: equality here means "the same stored value" (undo, round trips).
            (Float(a), Float(b)) => a.to_bits() == b.to_bits(),
            (Str(a), Str(b)) => a == b,
            (List(a), List(b)) | (Tuple(a), Tuple(b)) | (Set(a), Set(b)) => a == b,
            (Numbers(a), Numbers(b)) => a == b,
            (List(a), Numbers(b)) | (Numbers(b), List(a)) => numbers::same_items(a, b),
            (Dict(a), Dict(b)) => a == b,
            (Type(a), Type(b)) => a == b,
            (Object(a), Object(b)) => a == b,
            (Opaque(a), Opaque(b)) => a == b,
            _ => false,
        }
    }
}

impl Value {
    pub fn str(s: impl Into<String>) -> Value {
        Value::Str(s.into())
    }

    pub fn is_none(&self) -> bool {
        matches!(self, Value::None)
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            Value::Bool(b) => Some(*b as i64),
            _ => None,
        }
    }

    pub fn as_dict(&self) -> Option<&Dict> {
        match self {
            Value::Dict(d) => Some(d),
            _ => None,
        }
    }

    /// An empty dict, the value of absent semantic data and meta data.
    pub fn empty_dict() -> Value {
        Value::Dict(Dict::new())
    }

    /// True for `{}` (RAFCON writes semantic data only when non-empty).
    pub fn is_empty_dict(&self) -> bool {
        matches!(self, Value::Dict(d) if d.is_empty())
    }

    /// `None` is always a valid default for any type.
    /// Otherwise Python's `isinstance(value, type)`, where the model can tell (`None` = unknown type).
    pub fn fits_type(&self, ty: &DataType) -> Option<bool> {
        if self.is_none() {
            return Some(true);
        }
        let name = ty.name();
        if name == "object" {
            return Some(true);
        }
        let own = self.python_type_name();
        if own == name {
            return Some(true);
        }
        // isinstance(True, int) is true: bool is a subclass of int.
        if name == "int" && matches!(self, Value::Bool(_)) {
            return Some(true);
        }
        if ty.is_builtin() && DataType::new(&own).is_builtin() {
            return Some(false);
        }
        // An instance of a class the model does not know (or a type it does not know) cannot be judged.
        Option::None
    }

    /// The Python type name of the value (`int`, `tuple`, `numpy.ndarray`, …).
    pub fn python_type_name(&self) -> String {
        match self {
            Value::None => "NoneType".into(),
            Value::Bool(_) => "bool".into(),
            Value::Int(_) | Value::BigInt(_) => "int".into(),
            Value::Float(_) => "float".into(),
            Value::Str(_) => "str".into(),
            Value::List(_) | Value::Numbers(_) => "list".into(),
            Value::Tuple(_) => "tuple".into(),
            Value::Set(_) => "set".into(),
            Value::Dict(_) => "dict".into(),
            Value::Type(_) => "type".into(),
            Value::Object(o) => DataType::from_type_string(&o.qualname).name().to_string(),
            Value::Opaque(o) => DataType::from_type_string(&o.0.type_name()).name().to_string(),
        }
    }

    /// Python `repr()` of the value.
    pub fn repr(&self) -> String {
        let mut s = String::new();
        repr::write_repr(self, &mut s);
        s
    }

    /// The jsonconversion encoding of the value (tuples and types tagged, keys sorted as RAFCON writes them).
    pub fn to_json(&self) -> Json {
        json::encode(self)
    }

    /// The same encoding, emitted into a sink (written to a file without building the tree).
    pub fn encode_into(&self, sink: &mut dyn JsonSink) {
        json::encode_into(self, sink)
    }

    /// Decodes a jsonconversion tree (spec 2.3: tags resolved, int-like keys turned into ints).
    pub fn from_json(j: Json) -> Value {
        json::decode(j)
    }

    /// Decodes GUI meta data (`meta_data.json`, `sm_meta_data.json`): tags resolved, keys kept as written, so
    /// that unchanged meta data is written back byte for byte.
    pub fn from_meta_json(j: Json) -> Value {
        json::decode_meta(j)
    }
}

impl From<i64> for Value {
    fn from(i: i64) -> Self {
        Value::Int(i)
    }
}

impl From<f64> for Value {
    fn from(f: f64) -> Self {
        Value::Float(f)
    }
}

impl From<bool> for Value {
    fn from(b: bool) -> Self {
        Value::Bool(b)
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Self {
        Value::Str(s.to_string())
    }
}

impl From<String> for Value {
    fn from(s: String) -> Self {
        Value::Str(s)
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

/// The data type of a data port or scoped variable: a Python type given by name.
/// Builtins are stored by their bare name (`int`, `NoneType`); other types by their dotted name
/// (`numpy.ndarray`). In files builtins are written with RAFCON's Python-2 module name, `__builtin__.int`.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DataType(Arc<str>);

/// Python builtin type names that may appear as port types.
const BUILTIN_TYPES: &[&str] = &[
    "int",
    "float",
    "str",
    "bool",
    "list",
    "dict",
    "tuple",
    "set",
    "frozenset",
    "object",
    "NoneType",
    "bytes",
    "bytearray",
    "complex",
    "type",
    "unicode",
    "long",
    "basestring",
];

impl DataType {
    /// Builds a type from a user-given name: `int`, `NoneType`/`None`, `__builtin__.int`, `numpy.ndarray`.
    pub fn new(name: &str) -> DataType {
        DataType::from_type_string(name)
    }

    pub fn none_type() -> DataType {
        DataType(Arc::from("NoneType"))
    }

    pub fn object() -> DataType {
        DataType(Arc::from("object"))
    }

    /// Parses the `__type__` string of a file. RAFCON compat (spec 2.3): a name ending in `NoneType` is
    /// NoneType; `__builtin__.` and `builtins.` prefixes denote builtins.
    pub fn from_type_string(s: &str) -> DataType {
        let s = s.trim();
        if s.ends_with("NoneType") || s == "None" {
            return DataType::none_type();
        }
        let bare = s.strip_prefix("__builtin__.").or_else(|| s.strip_prefix("builtins.")).unwrap_or(s);
        DataType(Arc::from(bare))
    }

    /// The `__type__` string RAFCON writes (`__builtin__.int`, `numpy.ndarray`).
    pub fn to_type_string(&self) -> String {
        if self.0.contains('.') { self.0.to_string() } else { format!("__builtin__.{}", self.0) }
    }

    /// Short name: `int`, `numpy.ndarray`.
    pub fn name(&self) -> &str {
        &self.0
    }

    pub fn is_builtin(&self) -> bool {
        !self.0.contains('.') && BUILTIN_TYPES.contains(&&*self.0)
    }

    /// A name the model can resolve without Python: a builtin, or a dotted importable-looking name.
    /// (RAFCON imports dotted names; whether the module exists is checked by the script host.)
    pub fn is_resolvable(&self) -> bool {
        if self.is_builtin() {
            return true;
        }
        self.0.contains('.')
            && self.0.split('.').all(|p| !p.is_empty() && p.chars().all(|c| c.is_alphanumeric() || c == '_'))
    }

    /// The single-inheritance ancestors of the type as far as the model knows them
    /// (`bool` → `int` → `object`; everything else → `object`).
    fn ancestors(&self) -> Vec<&str> {
        match &*self.0 {
            "object" => vec![],
            "bool" => vec!["int", "object"],
            _ => vec!["object"],
        }
    }

    /// RAFCON compat (spec 3.3 rule 7): a data flow from `self` to `target` is valid if the source is
    /// `object`, or the target equals the source or one of its single-inheritance ancestors.
    /// `None` when the answer depends on classes only Python knows (two different non-builtin types).
    pub fn flows_into(&self, target: &DataType) -> Option<bool> {
        if &*self.0 == "object" || self == target || self.ancestors().contains(&target.name()) {
            return Some(true);
        }
        if self.is_builtin() && target.is_builtin() {
            return Some(false);
        }
        if self.is_builtin() && !target.is_builtin() {
            // A builtin's ancestors are all known: a foreign class is none of them.
            return Some(false);
        }
        Option::None
    }
}

impl fmt::Debug for DataType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "DataType({})", self.0)
    }
}

impl fmt::Display for DataType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl serde::Serialize for DataType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

impl<'de> serde::Deserialize<'de> for DataType {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Ok(DataType::new(&s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_strings_use_the_python2_builtin_module() {
        let t = DataType::from_type_string("__builtin__.int");
        assert_eq!(t.name(), "int");
        assert_eq!(t.to_type_string(), "__builtin__.int");
        assert_eq!(DataType::from_type_string("builtins.str").to_type_string(), "__builtin__.str");
        assert_eq!(DataType::from_type_string("types.NoneType").to_type_string(), "__builtin__.NoneType");
        assert_eq!(DataType::from_type_string("numpy.ndarray").to_type_string(), "numpy.ndarray");
    }

    #[test]
    fn data_flow_type_compatibility_follows_single_inheritance() {
        let t = DataType::new;
        assert_eq!(t("bool").flows_into(&t("int")), Some(true));
        assert_eq!(t("int").flows_into(&t("object")), Some(true));
        assert_eq!(t("str").flows_into(&t("object")), Some(true));
        assert_eq!(t("object").flows_into(&t("int")), Some(true));
        assert_eq!(t("int").flows_into(&t("float")), Some(false));
        assert_eq!(t("float").flows_into(&t("int")), Some(false));
        assert_eq!(t("int").flows_into(&t("bool")), Some(false));
        assert_eq!(t("list").flows_into(&t("tuple")), Some(false));
        assert_eq!(t("numpy.ndarray").flows_into(&t("numpy.ndarray")), Some(true));
        assert_eq!(t("numpy.ndarray").flows_into(&t("pandas.DataFrame")), None);
    }

    #[test]
    fn isinstance_rules_for_defaults() {
        assert_eq!(Value::Int(0).fits_type(&DataType::new("float")), Some(false));
        assert_eq!(Value::Bool(true).fits_type(&DataType::new("int")), Some(true));
        assert_eq!(Value::None.fits_type(&DataType::new("int")), Some(true));
        assert_eq!(Value::Int(1).fits_type(&DataType::new("object")), Some(true));
        assert_eq!(Value::Int(1).fits_type(&DataType::new("numpy.ndarray")), None);
    }

    #[test]
    fn keys_sort_ints_numerically_before_strings() {
        let mut keys = [Key::from_json_key("10"), Key::from_json_key("-2"), Key::from_json_key("a"), Key::Int(9)];
        keys.sort();
        let printed: Vec<String> = keys.iter().map(Key::to_json_key).collect();
        assert_eq!(printed, ["-2", "9", "10", "a"]);
    }
}
