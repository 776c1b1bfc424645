//! The config reader against PyYAML: every case of `tests/data/yaml/cases.txt` must read as
//! `yaml.safe_load` reads it (recorded in `expected.json` by `tools/yaml_expected.py`), or fail where
//! PyYAML fails.

use rafcon_format::yaml::{YamlValue, load};
use rafcon_model::value::float_repr;
use serde_json::{Value as J, json};

fn data(name: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/yaml").join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The form `tools/yaml_expected.py` writes.
fn encode(v: &YamlValue) -> J {
    match v {
        YamlValue::Null => J::Null,
        YamlValue::Bool(b) => json!(b),
        YamlValue::Int(i) => json!({ "int": i.to_string() }),
        YamlValue::Float(f) if f.is_nan() => json!({ "float": "nan" }),
        YamlValue::Float(f) if f.is_infinite() => json!({ "float": if *f > 0.0 { "inf" } else { "-inf" } }),
        YamlValue::Float(f) => json!({ "float": float_repr(*f) }),
        YamlValue::Str(s) => json!(s),
        YamlValue::Timestamp(_) => json!({ "timestamp": null }),
        YamlValue::Binary(b) => json!({ "binary": b }),
        YamlValue::Seq(items) => J::Array(items.iter().map(encode).collect()),
        YamlValue::Map(entries) => {
            json!({ "map": entries.iter().map(|(k, v)| json!([encode(k), encode(v)])).collect::<Vec<_>>() })
        }
    }
}

fn cases(text: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, Vec<&str>)> = Vec::new();
    for line in text.split('\n') {
        match line.strip_prefix("#### ") {
            Some(name) => out.push((name.trim().to_string(), Vec::new())),
            None => {
                if let Some(last) = out.last_mut() {
                    last.1.push(line);
                }
            }
        }
    }
    out.into_iter().map(|(n, lines)| (n, lines.join("\n"))).collect()
}

#[test]
fn every_case_reads_as_pyyaml_safe_load_reads_it() {
    let expected: J = serde_json::from_str(&data("expected.json")).unwrap();
    let cases = cases(&data("cases.txt"));
    assert!(cases.len() >= 30, "the case file is read: {} cases", cases.len());
    let mut differ = Vec::new();
    for (name, text) in &cases {
        let want = &expected[name.as_str()];
        assert!(!want.is_null(), "{name} has no expectation: rerun tools/yaml_expected.py");
        let got = match load(text) {
            Ok(v) => json!({ "value": encode(&v) }),
            Err(_) => json!({ "error": true }),
        };
        if &got != want {
            differ.push(format!("{name}:\n  rafcon-rs {got}\n  PyYAML    {want}"));
        }
    }
    assert!(differ.is_empty(), "{} of {} cases differ from PyYAML:\n{}", differ.len(), cases.len(), differ.join("\n"));
}
