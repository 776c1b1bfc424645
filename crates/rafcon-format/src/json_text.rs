//! JSON text as RAFCON reads and writes it: Python's `json.loads`, and `json.dumps(indent=4,
//! separators=(', ', ': '), ensure_ascii=True)` without a final newline (spec 2.3).

use rafcon_model::Json;
use rafcon_model::value::float_repr;
use std::fmt::Write;

/// Deeper nesting than this is refused (Python's own limit is similar); it keeps hostile files from
/// exhausting the stack.
const MAX_DEPTH: usize = 512;

/// A syntax error with its 1-based line and column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at line {line}, column {column}")]
pub struct JsonError {
    pub message: String,
    pub line: usize,
    pub column: usize,
}

/// Parses JSON text as Python's `json.loads` does (also `NaN`, `Infinity`, `-Infinity`; big integers).
pub fn parse(text: &str) -> Result<Json, JsonError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser { s: text.as_bytes(), i: 0, text };
    p.ws();
    let v = p.value(0)?;
    p.ws();
    if p.i < p.s.len() {
        return Err(p.error("extra data after the JSON value"));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
}

impl Parser<'_> {
    fn error(&self, message: &str) -> JsonError {
        let upto = &self.s[..self.i.min(self.s.len())];
        let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = upto.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
        let column = String::from_utf8_lossy(&upto[line_start..]).chars().count() + 1;
        JsonError { message: message.to_string(), line, column }
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && matches!(self.s[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn lit(&mut self, word: &str, v: Json) -> Result<Json, JsonError> {
        if self.s[self.i..].starts_with(word.as_bytes()) {
            self.i += word.len();
            Ok(v)
        } else {
            Err(self.error("expecting a value"))
        }
    }

    fn value(&mut self, depth: usize) -> Result<Json, JsonError> {
        if depth > MAX_DEPTH {
            return Err(self.error("nesting too deep"));
        }
        match self.s.get(self.i) {
            None => Err(self.error("expecting a value, found the end of the file")),
            Some(b'{') => self.object(depth),
            Some(b'[') => self.array(depth),
            Some(b'"') => Ok(Json::Str(self.string()?)),
            Some(b't') => self.lit("true", Json::Bool(true)),
            Some(b'f') => self.lit("false", Json::Bool(false)),
            Some(b'n') => self.lit("null", Json::Null),
            Some(b'N') => self.lit("NaN", Json::Float(f64::NAN)),
            Some(b'I') => self.lit("Infinity", Json::Float(f64::INFINITY)),
            Some(b'-') if self.s[self.i..].starts_with(b"-Infinity") => {
                self.lit("-Infinity", Json::Float(f64::NEG_INFINITY))
            }
            Some(b'-' | b'0'..=b'9') => self.number(),
            Some(_) => Err(self.error("expecting a value")),
        }
    }

    fn object(&mut self, depth: usize) -> Result<Json, JsonError> {
        self.i += 1;
        let mut entries = Vec::new();
        self.ws();
        if self.s.get(self.i) == Some(&b'}') {
            self.i += 1;
            return Ok(Json::Object(entries));
        }
        loop {
            self.ws();
            if self.s.get(self.i) != Some(&b'"') {
                return Err(self.error("expecting a property name enclosed in double quotes"));
            }
            let key = self.string()?;
            self.ws();
            if self.s.get(self.i) != Some(&b':') {
                return Err(self.error("expecting ':' delimiter"));
            }
            self.i += 1;
            self.ws();
            let v = self.value(depth + 1)?;
            entries.push((key, v));
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => self.i += 1,
                Some(b'}') => {
                    self.i += 1;
                    return Ok(Json::Object(entries));
                }
                _ => return Err(self.error("expecting ',' delimiter or '}'")),
            }
        }
    }

    fn array(&mut self, depth: usize) -> Result<Json, JsonError> {
        self.i += 1;
        let mut items = Vec::new();
        self.ws();
        if self.s.get(self.i) == Some(&b']') {
            self.i += 1;
            return Ok(Json::Array(items));
        }
        loop {
            self.ws();
            items.push(self.value(depth + 1)?);
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => self.i += 1,
                Some(b']') => {
                    self.i += 1;
                    return Ok(Json::Array(items));
                }
                _ => return Err(self.error("expecting ',' delimiter or ']'")),
            }
        }
    }

    fn hex4(&mut self) -> Result<u32, JsonError> {
        let h = self.text.get(self.i..self.i + 4).ok_or_else(|| self.error("invalid \\uXXXX escape"))?;
        let v = u32::from_str_radix(h, 16).map_err(|_| self.error("invalid \\uXXXX escape"))?;
        self.i += 4;
        Ok(v)
    }

    fn string(&mut self) -> Result<String, JsonError> {
        self.i += 1;
        let mut out = String::new();
        loop {
            let start = self.i;
            while self.i < self.s.len() && !matches!(self.s[self.i], b'"' | b'\\') && self.s[self.i] >= 0x20 {
                self.i += 1;
            }
            out.push_str(&self.text[start..self.i]);
            match self.s.get(self.i) {
                None => return Err(self.error("unterminated string")),
                Some(b'"') => {
                    self.i += 1;
                    return Ok(out);
                }
                Some(b'\\') => {
                    self.i += 1;
                    let e = *self.s.get(self.i).ok_or_else(|| self.error("unterminated string"))?;
                    self.i += 1;
                    match e {
                        b'"' => out.push('"'),
                        b'\\' => out.push('\\'),
                        b'/' => out.push('/'),
                        b'b' => out.push('\u{8}'),
                        b'f' => out.push('\u{c}'),
                        b'n' => out.push('\n'),
                        b'r' => out.push('\r'),
                        b't' => out.push('\t'),
                        b'u' => {
                            let hi = self.hex4()?;
                            let code = if (0xD800..0xDC00).contains(&hi) && self.s[self.i..].starts_with(b"\\u") {
                                let save = self.i;
                                self.i += 2;
                                let lo = self.hex4()?;
                                if (0xDC00..0xE000).contains(&lo) {
                                    0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                                } else {
                                    self.i = save;
                                    hi
                                }
                            } else {
                                hi
                            };
                            // A lone surrogate has no UTF-8 form: it becomes U+FFFD.
                            out.push(char::from_u32(code).unwrap_or('\u{fffd}'));
                        }
                        _ => {
                            self.i -= 1;
                            return Err(self.error("invalid \\escape"));
                        }
                    }
                }
                Some(_) => return Err(self.error("invalid control character in string")),
            }
        }
    }

    fn number(&mut self) -> Result<Json, JsonError> {
        let start = self.i;
        if self.s[self.i] == b'-' {
            self.i += 1;
        }
        let digits_start = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
            self.i += 1;
        }
        let int_digits = self.i - digits_start;
        if int_digits == 0 {
            return Err(self.error("expecting a value"));
        }
        if int_digits > 1 && self.s[digits_start] == b'0' {
            // Python reads `01` as `0` followed by extra data.
            self.i = digits_start + 1;
            return Err(self.error("extra data after the JSON value"));
        }
        let mut is_float = false;
        if self.s.get(self.i) == Some(&b'.') && self.s.get(self.i + 1).is_some_and(u8::is_ascii_digit) {
            is_float = true;
            self.i += 1;
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
        }
        if matches!(self.s.get(self.i), Some(b'e' | b'E')) {
            let mut j = self.i + 1;
            if matches!(self.s.get(j), Some(b'+' | b'-')) {
                j += 1;
            }
            if self.s.get(j).is_some_and(u8::is_ascii_digit) {
                is_float = true;
                self.i = j;
                while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                    self.i += 1;
                }
            }
        }
        let text = &self.text[start..self.i];
        if is_float {
            text.parse::<f64>().map(Json::Float).map_err(|_| self.error("invalid number"))
        } else {
            Ok(text
                .parse::<i64>()
                .map(Json::Int)
                .unwrap_or_else(|_| Json::BigInt(text.trim_start_matches('+').to_string())))
        }
    }
}

/// Writes `j` exactly as RAFCON does: 4-space indent, `", "` between items (so lines end in a space),
/// `": "` after keys, non-ASCII escaped, no final newline. Object entries are written in their order.
pub fn write(j: &Json) -> String {
    let mut out = String::with_capacity(1024);
    write_value(j, 0, &mut out);
    out
}

fn indent(level: usize, out: &mut String) {
    out.push('\n');
    for _ in 0..level {
        out.push_str("    ");
    }
}

fn write_value(j: &Json, level: usize, out: &mut String) {
    match j {
        Json::Null => out.push_str("null"),
        Json::Bool(true) => out.push_str("true"),
        Json::Bool(false) => out.push_str("false"),
        Json::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Json::BigInt(s) => out.push_str(s),
        Json::Float(f) => out.push_str(&float_repr(*f)),
        Json::Str(s) => write_string(s, out),
        Json::Array(items) => {
            if items.is_empty() {
                out.push_str("[]");
                return;
            }
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                indent(level + 1, out);
                write_value(v, level + 1, out);
            }
            indent(level, out);
            out.push(']');
        }
        Json::Object(entries) => {
            if entries.is_empty() {
                out.push_str("{}");
                return;
            }
            out.push('{');
            for (i, (k, v)) in entries.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                indent(level + 1, out);
                write_string(k, out);
                out.push_str(": ");
                write_value(v, level + 1, out);
            }
            indent(level, out);
            out.push('}');
        }
    }
}

/// Python's `ensure_ascii` string encoding: everything outside printable ASCII as `\uXXXX` (lowercase hex,
/// surrogate pairs beyond the BMP).
fn write_string(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\u{8}' => out.push_str("\\b"),
            '\u{c}' => out.push_str("\\f"),
            ' '..='~' => out.push(c),
            c => {
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_like_python_json_dumps_with_rafcons_options() {
        let j = Json::Object(vec![
            ("a".into(), Json::Int(1)),
            ("b".into(), Json::Array(vec![Json::Float(0.5), Json::Null])),
            ("c".into(), Json::Object(vec![])),
            ("d".into(), Json::Array(vec![])),
            ("e".into(), Json::Str("Grüße \"x\"\n\u{1F600}".into())),
        ]);
        let want = "{\n    \"a\": 1, \n    \"b\": [\n        0.5, \n        null\n    ], \n    \"c\": {}, \n    \"d\": [], \n    \"e\": \"Gr\\u00fc\\u00dfe \\\"x\\\"\\n\\ud83d\\ude00\"\n}";
        assert_eq!(write(&j), want);
    }

    #[test]
    fn parses_what_python_parses() {
        let j = parse(" {\"x\": [1, -2.5e3, NaN, Infinity, -Infinity, true, null], \"y\": \"\\u00e9\\ud83d\\ude00\"} ")
            .unwrap();
        let Json::Object(e) = &j else { panic!() };
        assert_eq!(e[0].0, "x");
        let Json::Array(items) = &e[0].1 else { panic!() };
        assert_eq!(items[0], Json::Int(1));
        assert_eq!(items[1], Json::Float(-2500.0));
        assert!(matches!(items[2], Json::Float(f) if f.is_nan()));
        assert_eq!(items[4], Json::Float(f64::NEG_INFINITY));
        assert_eq!(e[1].1, Json::Str("é\u{1F600}".into()));
        assert_eq!(
            parse("123456789012345678901234567890").unwrap(),
            Json::BigInt("123456789012345678901234567890".into())
        );
    }

    #[test]
    fn syntax_errors_name_line_and_column() {
        let e = parse("{\n    \"a\": 1,\n    \"b\" 2\n}").unwrap_err();
        assert_eq!((e.line, e.column), (3, 9));
        assert!(parse("").is_err());
        assert!(parse("{\"a\": \"x\ty\"}").is_err(), "control characters are refused in strings");
        assert!(parse("[1] 2").is_err());
        assert!(parse("01").is_err());
        let deep = "[".repeat(100_000);
        assert!(parse(&deep).unwrap_err().message.contains("too deep"));
    }

    #[test]
    fn text_round_trips() {
        let text =
            "{\n    \"k\": [\n        1.0, \n        1e-05, \n        {\n            \"z\": false\n        }\n    ]\n}";
        assert_eq!(write(&parse(text).unwrap()), text);
    }
}
