//! `ts_rs::TS` (feature `ts`) for the model's types with a serde form of their own: ids and paths are
//! strings, a [`Value`] is JSON as docs/protocol.md section 3 writes it, an [`IdMap`] a JSON object. Each is
//! described by a plain type of the same JSON form, which ts-rs exports under the model type's name.

use crate::id_map::IdMap;
use crate::ids::{StateId, StatePath};
use crate::value::{DataType, Value};
use std::collections::HashMap;
use ts_rs::{Config, TS, TypeVisitor};

/// Implements `TS` for `$for` as the TypeScript type of `$as`.
macro_rules! ts_as {
    ($as:ty: $($impl:tt)*) => {
        $($impl)* {
            type WithoutGenerics = <$as as TS>::WithoutGenerics;
            type OptionInnerType = <$as as TS>::OptionInnerType;
            fn ident(cfg: &Config) -> String { <$as as TS>::ident(cfg) }
            fn name(cfg: &Config) -> String { <$as as TS>::name(cfg) }
            fn inline(cfg: &Config) -> String { <$as as TS>::inline(cfg) }
            fn inline_flattened(cfg: &Config) -> String { <$as as TS>::inline_flattened(cfg) }
            fn visit_dependencies(v: &mut impl TypeVisitor) where Self: 'static { <$as as TS>::visit_dependencies(v) }
            fn visit_generics(v: &mut impl TypeVisitor) where Self: 'static { <$as as TS>::visit_generics(v) }
            fn decl(cfg: &Config) -> String { <$as as TS>::decl(cfg) }
            fn decl_concrete(cfg: &Config) -> String { <$as as TS>::decl_concrete(cfg) }
            fn output_path() -> Option<std::path::PathBuf> { <$as as TS>::output_path() }
        }
    };
}

/// A state id (`"GLSUJY"`).
#[derive(TS)]
#[ts(rename = "StateId")]
#[allow(dead_code)]
pub struct StateIdTs(String);

/// State ids joined by `/` from the root (`"GLSUJY/SMCOIB"`).
#[derive(TS)]
#[ts(rename = "StatePath")]
#[allow(dead_code)]
pub struct StatePathTs(String);

/// A Python type name: `int`, `float`, `str`, `bool`, `list`, `dict`, `tuple`, `object`, `NoneType` or a
/// dotted name such as `numpy.ndarray`.
#[derive(TS)]
#[ts(rename = "DataType")]
#[allow(dead_code)]
pub struct DataTypeTs(String);

/// A value in RAFCON's JSON conventions: tuples `{"__jsonqualname__": "__builtin__.tuple", "items": […]}`,
/// types `{"__type__": "__builtin__.int"}`, objects without a JSON form `{"__jsonqualname__", "repr"}`,
/// `NaN`/`Infinity` as strings.
#[derive(TS)]
#[ts(rename = "Value", untagged)]
#[allow(dead_code)]
pub enum ValueTs {
    Null(()),
    Bool(bool),
    Number(f64),
    String(String),
    List(Vec<ValueTs>),
    Object(HashMap<String, ValueTs>),
}

ts_as!(StateIdTs: impl TS for StateId);
ts_as!(StatePathTs: impl TS for StatePath);
ts_as!(DataTypeTs: impl TS for DataType);
ts_as!(ValueTs: impl TS for Value);
// JSON object keys are strings, whatever the id type.
ts_as!(HashMap<String, V>: impl<K: 'static, V: TS> TS for IdMap<K, V>);
