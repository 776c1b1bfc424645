//! The data type of a data port or scoped variable: a Python type given by name.

use std::fmt;
use std::sync::Arc;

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
