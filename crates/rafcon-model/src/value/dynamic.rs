//! The dynamic value with Python's distinctions (int vs float, int dict keys, tuples, None): [`Value`], its
//! [`Key`]s and [`Dict`]s, runtime-only [`Opaque`] objects, and long number lists packed as [`Numbers`].

use super::data_type::DataType;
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
            (List(a), Numbers(b)) | (Numbers(b), List(a)) => same_items(a, b),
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

/// Lists at least this long are packed when all their items are ints (or all floats).
pub const PACKED_MIN: usize = 4096;

/// A Python list of ints that fit `i64` or of floats, stored packed. It is a `list` like
/// [`Value::List`], and equal to the list of the same items; only decoding long JSON arrays makes one.
#[derive(Clone, Debug)]
pub enum Numbers {
    /// Ints that all fit `i32`.
    Small(Vec<i32>),
    Ints(Vec<i64>),
    Floats(Vec<f64>),
}

impl Numbers {
    /// The items as packed numbers, if they all are ints (not bools) or all floats.
    pub fn pack(items: &[Value]) -> Option<Numbers> {
        let mut n = match items.first()? {
            Value::Int(_) => Numbers::Small(Vec::with_capacity(items.len())),
            Value::Float(_) => Numbers::Floats(Vec::with_capacity(items.len())),
            _ => return None,
        };
        for v in items {
            if !n.push(v) {
                return None;
            }
        }
        Some(n)
    }

    /// Appends `v` if it is a number of this list's kind (ints widen to `i64` when needed); `false` if not.
    pub fn push(&mut self, v: &Value) -> bool {
        match (&mut *self, v) {
            (Numbers::Small(s), Value::Int(i)) => match i32::try_from(*i) {
                Ok(small) => s.push(small),
                Err(_) => {
                    let mut wide: Vec<i64> = Vec::with_capacity(s.capacity());
                    wide.extend(s.iter().map(|x| i64::from(*x)));
                    wide.push(*i);
                    *self = Numbers::Ints(wide);
                }
            },
            (Numbers::Ints(s), Value::Int(i)) => s.push(*i),
            (Numbers::Floats(s), Value::Float(f)) => s.push(*f),
            _ => return false,
        }
        true
    }

    /// Room for `n` more items.
    pub fn reserve(&mut self, n: usize) {
        match self {
            Numbers::Small(s) => s.reserve_exact(n),
            Numbers::Ints(s) => s.reserve_exact(n),
            Numbers::Floats(s) => s.reserve_exact(n),
        }
    }

    pub fn shrink_to_fit(&mut self) {
        match self {
            Numbers::Small(s) => s.shrink_to_fit(),
            Numbers::Ints(s) => s.shrink_to_fit(),
            Numbers::Floats(s) => s.shrink_to_fit(),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Numbers::Small(s) => s.len(),
            Numbers::Ints(s) => s.len(),
            Numbers::Floats(s) => s.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Item `i` as a value.
    pub fn get(&self, i: usize) -> Option<Value> {
        match self {
            Numbers::Small(s) => s.get(i).map(|x| Value::Int(i64::from(*x))),
            Numbers::Ints(s) => s.get(i).map(|x| Value::Int(*x)),
            Numbers::Floats(s) => s.get(i).map(|x| Value::Float(*x)),
        }
    }

    /// The items as values.
    pub fn iter(&self) -> impl Iterator<Item = Value> + '_ {
        (0..self.len()).filter_map(|i| self.get(i))
    }

    /// The list unpacked.
    pub fn to_values(&self) -> Vec<Value> {
        self.iter().collect()
    }
}

impl PartialEq for Numbers {
    /// Item by item as [`Value`] compares them (floats bitwise), whatever the packing.
    fn eq(&self, other: &Numbers) -> bool {
        self.len() == other.len() && self.iter().zip(other.iter()).all(|(a, b)| a == b)
    }
}

/// Whether a list of values and a packed list hold the same items.
pub fn same_items(list: &[Value], n: &Numbers) -> bool {
    list.len() == n.len() && list.iter().zip(n.iter()).all(|(a, b)| *a == b)
}

/// Python's `int(s)` for base-10 strings: surrounding whitespace, a sign, digits with single underscores
/// between them. Values beyond `i64` are not ints here (they stay strings).
pub fn parse_python_int(s: &str) -> Option<i64> {
    let t = s.trim_matches(|c: char| c.is_whitespace());
    let (neg, body) = match t.as_bytes().first()? {
        b'-' => (true, &t[1..]),
        b'+' => (false, &t[1..]),
        _ => (false, t),
    };
    let bytes = body.as_bytes();
    if bytes.is_empty() || bytes[0] == b'_' || bytes[bytes.len() - 1] == b'_' {
        return None;
    }
    let mut digits = String::with_capacity(bytes.len());
    let mut prev_underscore = false;
    for &b in bytes {
        if b == b'_' {
            if prev_underscore {
                return None;
            }
            prev_underscore = true;
        } else if b.is_ascii_digit() {
            prev_underscore = false;
            digits.push(b as char);
        } else {
            return None;
        }
    }
    let n: i64 = digits.parse().ok()?;
    Some(if neg { -n } else { n })
}
