//! YAML read as RAFCON reads its config files: PyYAML's `yaml.safe_load` (YAML 1.1). The syntax is
//! libyaml's (through `libyaml-safer`, the parser PyYAML's C loader uses), the values are PyYAML's:
//! plain scalars resolve by YAML 1.1's rules (`yes`/`no`/`on`/`off` are booleans, `010` is octal, `1:30`
//! is sexagesimal, `~` and an empty value are null, `1e3` is a string), merge keys (`<<`) are merged,
//! anchors and aliases are followed, and a later duplicate key replaces an earlier one.

use libyaml_safer::{EventData, Parser, ScalarStyle};
use std::collections::HashMap;

/// A value as `yaml.safe_load` returns it.
#[derive(Clone, Debug, PartialEq)]
pub enum YamlValue {
    Null,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    /// A YAML 1.1 timestamp (`2001-12-14`, `2001-12-14 21:59:43.10 -5`), as written.
    Timestamp(String),
    /// `!!binary`: base64 text, kept as written (without whitespace).
    Binary(String),
    Seq(Vec<YamlValue>),
    /// A mapping in file order (PyYAML's dict keeps insertion order; a duplicate key keeps its first place).
    Map(Vec<(YamlValue, YamlValue)>),
}

/// Why a text is not YAML that `yaml.safe_load` reads, with the place (1-based line and column).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message} (line {line}, column {column})")]
pub struct YamlError {
    pub message: String,
    pub line: u64,
    pub column: u64,
}

impl YamlValue {
    /// The value of `key` in a mapping with string keys.
    pub fn get(&self, key: &str) -> Option<&YamlValue> {
        match self {
            YamlValue::Map(entries) => {
                entries.iter().find(|(k, _)| matches!(k, YamlValue::Str(s) if s == key)).map(|(_, v)| v)
            }
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            YamlValue::Str(s) => Some(s),
            _ => None,
        }
    }

    /// The text Python's `str()` gives for a scalar (what RAFCON gets when it treats a value as text).
    pub fn python_str(&self) -> Option<String> {
        Some(match self {
            YamlValue::Null => "None".into(),
            YamlValue::Bool(b) => if *b { "True" } else { "False" }.into(),
            YamlValue::Int(i) => i.to_string(),
            YamlValue::Float(f) => python_float(*f),
            YamlValue::Str(s) | YamlValue::Timestamp(s) => s.clone(),
            _ => return None,
        })
    }
}

/// Python's `str(float)`.
fn python_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        rafcon_model::value::float_repr(f)
    }
}

/// Reads one YAML document as `yaml.safe_load` does: an empty stream is `Null`, more than one document an
/// error.
pub fn load(text: &str) -> Result<YamlValue, YamlError> {
    let mut bytes = text.as_bytes();
    let mut parser = Parser::new();
    parser.set_input_string(&mut bytes);
    let mut reader = Reader { parser, anchors: HashMap::new(), line: 0, column: 0 };
    let mut value = YamlValue::Null;
    let mut documents = 0;
    loop {
        match reader.next()? {
            EventData::StreamEnd => return Ok(value),
            EventData::DocumentStart { .. } => {
                documents += 1;
                if documents > 1 {
                    return Err(reader.error("expected a single document in the stream, but found another document"));
                }
                let first = reader.next()?;
                value = reader.node(first)?;
                match reader.next()? {
                    EventData::DocumentEnd { .. } => {}
                    _ => return Err(reader.error("expected the end of the document")),
                }
                reader.anchors.clear();
            }
            _ => {}
        }
    }
}

struct Reader<'a, 'b> {
    parser: Parser<&'a mut &'b [u8]>,
    anchors: HashMap<String, YamlValue>,
    line: u64,
    column: u64,
}

const TAG: &str = "tag:yaml.org,2002:";

impl Reader<'_, '_> {
    fn next(&mut self) -> Result<EventData, YamlError> {
        match self.parser.parse() {
            Ok(event) => {
                self.line = event.start_mark.line + 1;
                self.column = event.start_mark.column + 1;
                Ok(event.data)
            }
            Err(e) => {
                let mark = e.problem_mark().unwrap_or_default();
                let message = match e.context() {
                    Some(context) => format!("{context}: {}", e.problem()),
                    None => e.problem().to_string(),
                };
                Err(YamlError { message, line: mark.line + 1, column: mark.column + 1 })
            }
        }
    }

    fn error(&self, message: impl Into<String>) -> YamlError {
        YamlError { message: message.into(), line: self.line, column: self.column }
    }

    fn remember(&mut self, anchor: Option<String>, value: YamlValue) -> YamlValue {
        if let Some(a) = anchor {
            self.anchors.insert(a, value.clone());
        }
        value
    }

    fn node(&mut self, event: EventData) -> Result<YamlValue, YamlError> {
        match event {
            EventData::Alias { anchor } => self
                .anchors
                .get(&anchor)
                .cloned()
                .ok_or_else(|| self.error(format!("found undefined alias {anchor:?}"))),
            EventData::Scalar { anchor, tag, value, style, .. } => {
                let v = self.scalar(tag.as_deref(), value, style)?;
                Ok(self.remember(anchor, v))
            }
            EventData::SequenceStart { anchor, tag, .. } => {
                self.check_collection_tag(tag.as_deref(), "seq")?;
                let mut items = Vec::new();
                loop {
                    match self.next()? {
                        EventData::SequenceEnd => break,
                        e => items.push(self.node(e)?),
                    }
                }
                Ok(self.remember(anchor, YamlValue::Seq(items)))
            }
            EventData::MappingStart { anchor, tag, .. } => {
                self.check_collection_tag(tag.as_deref(), "map")?;
                let map = self.mapping()?;
                Ok(self.remember(anchor, map))
            }
            _ => Err(self.error("expected a node")),
        }
    }

    fn check_collection_tag(&self, tag: Option<&str>, kind: &str) -> Result<(), YamlError> {
        match tag {
            None | Some("!") => Ok(()),
            Some(t) if t.strip_prefix(TAG) == Some(kind) => Ok(()),
            Some(t) => Err(self.error(format!("could not determine a constructor for the tag {t:?}"))),
        }
    }

    /// A mapping's entries; merge keys (`<<: *a` or `<<: [*a, *b]`) add the entries the mapping does not
    /// set itself, earlier merged mappings winning over later ones (PyYAML's `flatten_mapping`).
    fn mapping(&mut self) -> Result<YamlValue, YamlError> {
        let mut own: Vec<(YamlValue, YamlValue)> = Vec::new();
        let mut merged: Vec<(YamlValue, YamlValue)> = Vec::new();
        loop {
            let key_event = match self.next()? {
                EventData::MappingEnd => break,
                e => e,
            };
            let is_merge = matches!(&key_event, EventData::Scalar { value, style: ScalarStyle::Plain, tag: None, .. } if value == "<<")
                || matches!(&key_event, EventData::Scalar { tag: Some(t), .. } if t == "tag:yaml.org,2002:merge");
            let key = self.node(key_event)?;
            let value_event = self.next()?;
            let value = self.node(value_event)?;
            if is_merge {
                let sources = match value {
                    YamlValue::Map(entries) => vec![entries],
                    YamlValue::Seq(items) => items
                        .into_iter()
                        .map(|m| match m {
                            YamlValue::Map(entries) => Ok(entries),
                            _ => Err(self.error("expected a mapping for merging")),
                        })
                        .collect::<Result<_, _>>()?,
                    _ => return Err(self.error("expected a mapping or list of mappings for merging")),
                };
                // The first mapping that has a key gives its value (and its place).
                for (k, v) in sources.into_iter().flatten() {
                    if !merged.iter().any(|(m, _)| same_key(m, &k)) {
                        merged.push((k, v));
                    }
                }
                continue;
            }
            if matches!(key, YamlValue::Seq(_) | YamlValue::Map(_)) {
                return Err(self.error("while constructing a mapping: found unhashable key"));
            }
            insert(&mut own, key, value);
        }
        for (k, v) in own {
            insert(&mut merged, k, v);
        }
        Ok(YamlValue::Map(merged))
    }

    fn scalar(&self, tag: Option<&str>, value: String, style: ScalarStyle) -> Result<YamlValue, YamlError> {
        let kind = match tag {
            // `!` alone: PyYAML resolves it like no tag at all.
            Some("!") | None if style == ScalarStyle::Plain => resolve_plain(&value),
            Some("!") => "str",
            Some(t) => match t.strip_prefix(TAG) {
                Some(k) => k,
                None => return Err(self.error(format!("could not determine a constructor for the tag {t:?}"))),
            },
            None => "str",
        };
        let bad = |what: &str| self.error(format!("{value:?} is not a valid {what}"));
        Ok(match kind {
            "str" => YamlValue::Str(value),
            "null" => YamlValue::Null,
            "bool" => match value.to_ascii_lowercase().as_str() {
                "yes" | "true" | "on" => YamlValue::Bool(true),
                "no" | "false" | "off" => YamlValue::Bool(false),
                _ => return Err(bad("boolean")),
            },
            "int" => YamlValue::Int(parse_int(&value).ok_or_else(|| bad("integer"))?),
            "float" => YamlValue::Float(parse_float(&value).ok_or_else(|| bad("float"))?),
            "timestamp" => YamlValue::Timestamp(value),
            "binary" => YamlValue::Binary(value.split_whitespace().collect()),
            "merge" | "value" => YamlValue::Str(value),
            other => return Err(self.error(format!("could not determine a constructor for the tag \"{TAG}{other}\""))),
        })
    }
}

/// Adds or replaces `key` (a replaced key keeps its place, like a Python dict).
fn insert(entries: &mut Vec<(YamlValue, YamlValue)>, key: YamlValue, value: YamlValue) {
    match entries.iter_mut().find(|(k, _)| same_key(k, &key)) {
        Some(slot) => slot.1 = value,
        None => entries.push((key, value)),
    }
}

/// Python's dict key equality: `1`, `1.0` and `True` are one key.
fn same_key(a: &YamlValue, b: &YamlValue) -> bool {
    let number = |v: &YamlValue| match v {
        YamlValue::Bool(b) => Some(f64::from(u8::from(*b))),
        YamlValue::Int(i) => Some(*i as f64),
        YamlValue::Float(f) => Some(*f),
        _ => None,
    };
    match (number(a), number(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// The YAML 1.1 tag PyYAML's resolver gives a plain scalar.
fn resolve_plain(s: &str) -> &'static str {
    match s {
        "" | "~" | "null" | "Null" | "NULL" => return "null",
        "yes" | "Yes" | "YES" | "no" | "No" | "NO" | "true" | "True" | "TRUE" | "false" | "False" | "FALSE" | "on"
        | "On" | "ON" | "off" | "Off" | "OFF" => return "bool",
        "<<" => return "merge",
        "=" => return "value",
        _ => {}
    }
    if is_float(s) {
        "float"
    } else if is_int(s) {
        "int"
    } else if is_timestamp(s) {
        "timestamp"
    } else {
        "str"
    }
}

fn all(s: &str, f: impl Fn(char) -> bool) -> bool {
    s.chars().all(f)
}

fn strip_sign(s: &str) -> &str {
    s.strip_prefix(['-', '+']).unwrap_or(s)
}

/// `[0-9][0-9_]*`
fn digits_underscores(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_digit()) && all(s, |c| c.is_ascii_digit() || c == '_')
}

/// `(?::[0-5]?[0-9])+` after a first part.
fn sexagesimal_tail(parts: &[&str]) -> bool {
    !parts.is_empty()
        && parts.iter().all(|p| {
            let b = p.as_bytes();
            match b.len() {
                1 => b[0].is_ascii_digit(),
                2 => (b'0'..=b'5').contains(&b[0]) && b[1].is_ascii_digit(),
                _ => false,
            }
        })
}

/// `[eE][-+][0-9]+`, optional
fn exponent_ok(e: &str) -> bool {
    e.is_empty()
        || (e.len() >= 3
            && e.starts_with(['e', 'E'])
            && e[1..].starts_with(['-', '+'])
            && all(&e[2..], |c| c.is_ascii_digit()))
}

fn is_float(s: &str) -> bool {
    let u = strip_sign(s);
    if matches!(u, ".inf" | ".Inf" | ".INF") {
        return true;
    }
    if matches!(s, ".nan" | ".NaN" | ".NAN") {
        return true;
    }
    // [-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    if let Some((whole, frac)) = u.split_once('.')
        && whole.contains(':')
    {
        let parts: Vec<&str> = whole.split(':').collect();
        return digits_underscores(parts[0])
            && sexagesimal_tail(&parts[1..])
            && all(frac, |c| c.is_ascii_digit() || c == '_');
    }
    let split_exp = |t: &str| match t.find(['e', 'E']) {
        Some(i) => (t[..i].to_string(), t[i..].to_string()),
        None => (t.to_string(), String::new()),
    };
    // \.[0-9][0-9_]*(?:[eE][-+][0-9]+)?  (no sign)
    if let Some(rest) = s.strip_prefix('.') {
        let (mantissa, exp) = split_exp(rest);
        return digits_underscores(&mantissa) && exponent_ok(&exp);
    }
    // [-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+][0-9]+)?
    let (mantissa, exp) = split_exp(u);
    match mantissa.split_once('.') {
        Some((whole, frac)) => {
            digits_underscores(whole) && all(frac, |c| c.is_ascii_digit() || c == '_') && exponent_ok(&exp)
        }
        None => false,
    }
}

fn is_int(s: &str) -> bool {
    let u = strip_sign(s);
    if let Some(b) = u.strip_prefix("0b") {
        return !b.is_empty() && all(b, |c| matches!(c, '0' | '1' | '_'));
    }
    if let Some(x) = u.strip_prefix("0x") {
        return !x.is_empty() && all(x, |c| c.is_ascii_hexdigit() || c == '_');
    }
    if let Some(o) = u.strip_prefix('0') {
        return o.is_empty() || all(o, |c| matches!(c, '0'..='7' | '_'));
    }
    if u.contains(':') {
        let parts: Vec<&str> = u.split(':').collect();
        return u.starts_with(|c: char| matches!(c, '1'..='9'))
            && digits_underscores(parts[0])
            && sexagesimal_tail(&parts[1..]);
    }
    u.starts_with(|c: char| matches!(c, '1'..='9')) && digits_underscores(u)
}

fn is_timestamp(s: &str) -> bool {
    let b = s.as_bytes();
    let d = |i: usize| b.get(i).is_some_and(u8::is_ascii_digit);
    let date_only = b.len() == 10 && (0..4).all(d) && b[4] == b'-' && d(5) && d(6) && b[7] == b'-' && d(8) && d(9);
    if date_only {
        return true;
    }
    // YYYY-M?M-D?D then [Tt] or blanks, H?H:MM:SS(.frac)?, optional zone: checked loosely by parts.
    let Some((date, rest)) = s.split_once(['T', 't', ' ', '\t']) else { return false };
    let dparts: Vec<&str> = date.split('-').collect();
    let date_ok = dparts.len() == 3
        && dparts[0].len() == 4
        && dparts.iter().all(|p| !p.is_empty() && p.len() <= 4 && all(p, |c| c.is_ascii_digit()))
        && dparts[1].len() <= 2
        && dparts[2].len() <= 2;
    if !date_ok {
        return false;
    }
    let rest = rest.trim_start_matches([' ', '\t']);
    let (time, zone) = match rest.find(['Z', '+', '-', ' ', '\t']) {
        Some(i) => (&rest[..i], rest[i..].trim_start_matches([' ', '\t'])),
        None => (rest, ""),
    };
    let (hms, frac) = time.split_once('.').unwrap_or((time, ""));
    let t: Vec<&str> = hms.split(':').collect();
    let time_ok = t.len() == 3
        && (1..=2).contains(&t[0].len())
        && t[1].len() == 2
        && t[2].len() == 2
        && t.iter().all(|p| all(p, |c| c.is_ascii_digit()))
        && all(frac, |c| c.is_ascii_digit());
    let zone_ok = zone.is_empty()
        || zone == "Z"
        || zone.strip_prefix(['+', '-']).is_some_and(|z| {
            let (h, m) = z.split_once(':').unwrap_or((z, "00"));
            (1..=2).contains(&h.len())
                && m.len() == 2
                && all(h, |c| c.is_ascii_digit())
                && all(m, |c| c.is_ascii_digit())
        });
    time_ok && zone_ok
}

fn parse_int(text: &str) -> Option<i128> {
    let v: String = text.chars().filter(|&c| c != '_').collect();
    let (sign, u) = match v.strip_prefix('-') {
        Some(r) => (-1, r),
        None => (1, v.strip_prefix('+').unwrap_or(&v)),
    };
    let magnitude = if u == "0" {
        0
    } else if let Some(b) = u.strip_prefix("0b") {
        i128::from_str_radix(b, 2).ok()?
    } else if let Some(x) = u.strip_prefix("0x") {
        i128::from_str_radix(x, 16).ok()?
    } else if u.starts_with('0') {
        i128::from_str_radix(u, 8).ok()?
    } else if u.contains(':') {
        let mut total: i128 = 0;
        for part in u.split(':') {
            total = total.checked_mul(60)?.checked_add(part.parse::<i128>().ok()?)?;
        }
        total
    } else {
        u.parse().ok()?
    };
    Some(sign * magnitude)
}

fn parse_float(text: &str) -> Option<f64> {
    let v: String = text.chars().filter(|&c| c != '_').collect::<String>().to_ascii_lowercase();
    let (sign, u) = match v.strip_prefix('-') {
        Some(r) => (-1.0, r),
        None => (1.0, v.strip_prefix('+').unwrap_or(&v)),
    };
    let magnitude = match u {
        ".inf" => f64::INFINITY,
        ".nan" => return Some(f64::NAN),
        _ if u.contains(':') => {
            let mut total = 0.0;
            for part in u.split(':') {
                total = total * 60.0 + part.parse::<f64>().ok()?;
            }
            total
        }
        _ => u.parse().ok()?,
    };
    Some(sign * magnitude)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(entries: &[(&str, YamlValue)]) -> YamlValue {
        YamlValue::Map(entries.iter().map(|(k, v)| (YamlValue::Str((*k).into()), v.clone())).collect())
    }

    #[test]
    fn a_flow_mapping_may_close_at_the_first_column_as_in_rafcons_own_config() {
        let text =
            "TYPE: SM_CONFIG\nLIBRARY_PATHS: {\n\"generic\": \"${RAFCON_LIB_PATH}/generic\",\n\"x\": 'y'\n}\nA: 1\n";
        let v = load(text).unwrap();
        assert_eq!(
            v.get("LIBRARY_PATHS"),
            Some(&map(&[
                ("generic", YamlValue::Str("${RAFCON_LIB_PATH}/generic".into())),
                ("x", YamlValue::Str("y".into()))
            ]))
        );
        assert_eq!(v.get("A"), Some(&YamlValue::Int(1)));
    }

    #[test]
    fn plain_scalars_resolve_by_yaml_1_1_and_quoted_ones_stay_strings() {
        let cases: &[(&str, YamlValue)] = &[
            ("yes", YamlValue::Bool(true)),
            ("Off", YamlValue::Bool(false)),
            ("'yes'", YamlValue::Str("yes".into())),
            ("y", YamlValue::Str("y".into())),
            ("~", YamlValue::Null),
            ("", YamlValue::Null),
            ("None", YamlValue::Str("None".into())),
            ("010", YamlValue::Int(8)),
            ("0o10", YamlValue::Str("0o10".into())),
            ("08", YamlValue::Str("08".into())),
            ("0x_1F", YamlValue::Int(31)),
            ("-0b101", YamlValue::Int(-5)),
            ("1_000", YamlValue::Int(1000)),
            ("1:30", YamlValue::Int(90)),
            ("1:30.5", YamlValue::Float(90.5)),
            ("1e3", YamlValue::Str("1e3".into())),
            ("1.0e+3", YamlValue::Float(1000.0)),
            ("1.", YamlValue::Float(1.0)),
            (".5", YamlValue::Float(0.5)),
            ("-.inf", YamlValue::Float(f64::NEG_INFINITY)),
            ("2001-12-14", YamlValue::Timestamp("2001-12-14".into())),
            ("!!str 12", YamlValue::Str("12".into())),
            ("!!int '12'", YamlValue::Int(12)),
        ];
        for (text, expected) in cases {
            assert_eq!(&load(&format!("v: {text}\n")).unwrap().get("v").cloned().unwrap(), expected, "{text}");
        }
    }

    #[test]
    fn merge_keys_anchors_and_duplicates_behave_as_in_pyyaml() {
        let text = "base: &b {a: 1, b: 2}\nother: &o {b: 3, c: 4}\nm:\n  <<: [*b, *o]\n  c: 5\n  c: 6\n";
        let v = load(text).unwrap();
        assert_eq!(
            v.get("m"),
            Some(&map(&[("a", YamlValue::Int(1)), ("b", YamlValue::Int(2)), ("c", YamlValue::Int(6))]))
        );
    }

    #[test]
    fn errors_say_where_and_two_documents_are_refused() {
        let e = load("a: [1, 2\n").unwrap_err();
        assert!(e.line >= 1 && !e.message.is_empty(), "{e}");
        assert!(load("a: 1\n---\nb: 2\n").unwrap_err().message.contains("single document"));
        assert!(load("a: !!python/object x\n").unwrap_err().message.contains("constructor"));
        assert!(load("? [1]\n: 2\n").unwrap_err().message.contains("unhashable"));
        assert_eq!(load("").unwrap(), YamlValue::Null);
    }
}
