//! Dynamic values with Python's distinctions (int vs float, int dict keys, tuples, None) and port data types.
//!
//! RAFCON's values are Python values. Defaults, runtime values, semantic data and GUI meta data are kept as
//! [`Value`]s; Python objects that have no such form travel through the engine as [`Opaque`] handles.

mod data_type;
mod dynamic;
mod json;
mod list_builder;
mod literal;
mod repr;

pub use data_type::DataType;
pub use dynamic::{Dict, Key, Numbers, ObjectValue, Opaque, OpaqueObject, PACKED_MIN, Value, parse_python_int};
pub use json::{Json, JsonSink, deserialize_meta, emit_json};
pub use list_builder::{ListBuilder, ListItem};
pub use literal::{LiteralError, convert_default, literal_eval};
pub use repr::float_repr;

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
