//! JSON text as RAFCON reads and writes it: Python's `json.loads`, and `json.dumps(indent=4,
//! separators=(', ', ': '), ensure_ascii=True)` without a final newline (spec 2.3).

use rafcon_model::Json;
use rafcon_model::value::float_repr;
use rafcon_model::value::{JsonSink, ListBuilder};

/// Deeper nesting than this is refused (Python's own limit is similar); it keeps hostile files from
/// exhausting the stack.
const MAX_DEPTH: usize = 512;

/// Arrays and objects longer than this get their own vector, at the size counted ahead (see
/// `Parser::count_rest`).
const LONG: usize = 4096;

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
    let mut p = Parser { s: text.as_bytes(), i: 0, text, items: Vec::new(), entries: Vec::new() };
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
    /// The items of the arrays being parsed (see [`Parser::array`]).
    items: Vec<Json>,
    /// The entries of the objects being parsed (see [`Parser::object`]).
    entries: Vec<(String, Json)>,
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

    /// The entries of an object go onto a stack shared by all objects being parsed and are moved into a
    /// vector of their exact size at the end: no vector grows by doubling, and none carries slack (the
    /// many tiny objects of meta and semantic data would). A long object gets its vector early, at the size
    /// counted ahead.
    fn object(&mut self, depth: usize) -> Result<Json, JsonError> {
        self.i += 1;
        self.ws();
        if self.s.get(self.i) == Some(&b'}') {
            self.i += 1;
            return Ok(Json::Object(Vec::new()));
        }
        let start = self.entries.len();
        let mut long: Option<Vec<(String, Json)>> = None;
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
            match &mut long {
                Some(entries) => entries.push((key, v)),
                None => self.entries.push((key, v)),
            }
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => {
                    self.i += 1;
                    if long.is_none() && self.entries.len() - start == LONG {
                        let mut entries = Vec::with_capacity(LONG + self.count_rest());
                        entries.extend(self.entries.drain(start..));
                        long = Some(entries);
                    }
                }
                Some(b'}') => {
                    self.i += 1;
                    let entries = long.unwrap_or_else(|| self.entries.drain(start..).collect());
                    return Ok(Json::Object(entries));
                }
                _ => return Err(self.error("expecting ',' delimiter or '}'")),
            }
        }
    }

    /// Items as the entries of [`Parser::object`]; a long array goes into a [`ListBuilder`], which keeps a
    /// long array of numbers packed (4 or 8 bytes an item instead of a node of 32).
    fn array(&mut self, depth: usize) -> Result<Json, JsonError> {
        self.i += 1;
        self.ws();
        if self.s.get(self.i) == Some(&b']') {
            self.i += 1;
            return Ok(Json::Array(Vec::new()));
        }
        let start = self.items.len();
        let mut long: Option<ListBuilder<Json>> = None;
        loop {
            self.ws();
            let v = self.value(depth + 1)?;
            match &mut long {
                Some(items) => items.push(v),
                None => self.items.push(v),
            }
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => {
                    self.i += 1;
                    if long.is_none() && self.items.len() - start == LONG {
                        let mut items = ListBuilder::default();
                        items.reserve(LONG + self.count_rest());
                        for v in self.items.drain(start..) {
                            items.push(v);
                        }
                        long = Some(items);
                    }
                }
                Some(b']') => {
                    self.i += 1;
                    return Ok(match long.map(ListBuilder::finish) {
                        None => Json::Array(self.items.drain(start..).collect()),
                        Some(Ok(n)) => Json::Numbers(Box::new(n)),
                        Some(Err(items)) => Json::Array(items),
                    });
                }
                _ => return Err(self.error("expecting ',' delimiter or ']'")),
            }
        }
    }

    /// How many items follow at this level, from just after a `,` up to the closing bracket (a hint: the
    /// parse itself checks the syntax).
    fn count_rest(&self) -> usize {
        let (s, mut i, mut depth, mut n) = (self.s, self.i, 0usize, 1usize);
        while i < s.len() {
            match s[i] {
                b'"' => {
                    i += 1;
                    while i < s.len() && s[i] != b'"' {
                        i += if s[i] == b'\\' { 2 } else { 1 };
                    }
                }
                b'[' | b'{' => depth += 1,
                b']' | b'}' if depth == 0 => return n,
                b']' | b'}' => depth -= 1,
                b',' if depth == 0 => n += 1,
                _ => {}
            }
            i += 1;
        }
        n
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
    let mut w = Writer::new(Vec::with_capacity(1024));
    rafcon_model::value::emit_json(j, &mut w);
    match w.finish() {
        // Only ASCII is written.
        Ok(bytes) => String::from_utf8(bytes).unwrap_or_default(),
        Err(_) => String::new(),
    }
}

/// A [`JsonSink`] that writes RAFCON's JSON text to `out` as it is produced, so that a huge value is
/// written without a copy of it in memory. The first write error is kept and returned by
/// [`Writer::finish`]; later writes are skipped.
pub struct Writer<W: std::io::Write> {
    out: W,
    /// The open arrays and objects: whether the next item is the first, whether it is empty.
    open: Vec<Open>,
    error: Option<std::io::Error>,
}

struct Open {
    first: bool,
    empty: bool,
    object: bool,
}

impl<W: std::io::Write> Writer<W> {
    pub fn new(out: W) -> Writer<W> {
        Writer { out, open: Vec::new(), error: None }
    }

    /// The output, or the first error writing it.
    pub fn finish(mut self) -> std::io::Result<W> {
        if self.error.is_none()
            && let Err(e) = self.out.flush()
        {
            self.error = Some(e);
        }
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }

    fn bytes(&mut self, b: &[u8]) {
        if self.error.is_none()
            && let Err(e) = self.out.write_all(b)
        {
            self.error = Some(e);
        }
    }

    fn newline(&mut self) {
        const SPACES: &[u8; 256] = &[b' '; 256];
        self.bytes(b"\n");
        let mut n = 4 * self.open.len();
        while n > 0 {
            let k = n.min(SPACES.len());
            self.bytes(&SPACES[..k]);
            n -= k;
        }
    }

    /// What comes before an item of an array (an object's values follow their key).
    fn before_value(&mut self) {
        if let Some(o) = self.open.last_mut()
            && !o.object
        {
            let first = std::mem::replace(&mut o.first, false);
            if !first {
                self.bytes(b", ");
            }
            self.newline();
        }
    }

    fn leaf(&mut self, text: &[u8]) {
        self.before_value();
        self.bytes(text);
    }

    fn begin(&mut self, len: usize, object: bool) {
        self.before_value();
        self.bytes(match (object, len) {
            (true, 0) => b"{}",
            (true, _) => b"{",
            (false, 0) => b"[]",
            (false, _) => b"[",
        });
        self.open.push(Open { first: true, empty: len == 0, object });
    }

    fn end(&mut self) {
        if let Some(o) = self.open.pop()
            && !o.empty
        {
            self.newline();
            self.bytes(if o.object { b"}" } else { b"]" });
        }
    }

    /// Python's `ensure_ascii` string encoding: everything outside printable ASCII as `\uXXXX` (lowercase
    /// hex, surrogate pairs beyond the BMP). Runs of plain characters are written as they are.
    fn string(&mut self, s: &str) {
        self.bytes(b"\"");
        let b = s.as_bytes();
        let (mut plain, mut i) = (0, 0);
        while i < b.len() {
            let escaped: &[u8] = match b[i] {
                b'"' => b"\\\"",
                b'\\' => b"\\\\",
                b'\n' => b"\\n",
                b'\r' => b"\\r",
                b'\t' => b"\\t",
                0x08 => b"\\b",
                0x0c => b"\\f",
                b' '..=b'~' => {
                    i += 1;
                    continue;
                }
                _ => b"",
            };
            self.bytes(&b[plain..i]);
            if escaped.is_empty() {
                // A control character or the first byte of a non-ASCII character: `\uXXXX` per UTF-16 unit.
                let c = s[i..].chars().next().unwrap_or('\u{fffd}');
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    self.bytes(format!("\\u{unit:04x}").as_bytes());
                }
                i += c.len_utf8();
            } else {
                self.bytes(escaped);
                i += 1;
            }
            plain = i;
        }
        self.bytes(&b[plain..]);
        self.bytes(b"\"");
    }
}

impl<W: std::io::Write> JsonSink for Writer<W> {
    fn null(&mut self) {
        self.leaf(b"null");
    }
    fn bool(&mut self, b: bool) {
        self.leaf(if b { b"true" } else { b"false" });
    }
    fn int(&mut self, i: i64) {
        self.before_value();
        if self.error.is_none()
            && let Err(e) = write!(self.out, "{i}")
        {
            self.error = Some(e);
        }
    }
    fn big_int(&mut self, digits: &str) {
        self.leaf(digits.as_bytes());
    }
    fn float(&mut self, f: f64) {
        self.leaf(float_repr(f).as_bytes());
    }
    fn str(&mut self, s: &str) {
        self.before_value();
        self.string(s);
    }
    fn begin_array(&mut self, len: usize) {
        self.begin(len, false);
    }
    fn end_array(&mut self) {
        self.end();
    }
    fn begin_object(&mut self, len: usize) {
        self.begin(len, true);
    }
    fn key(&mut self, k: &str) {
        if let Some(o) = self.open.last_mut() {
            let first = std::mem::replace(&mut o.first, false);
            if !first {
                self.bytes(b", ");
            }
        }
        self.newline();
        self.string(k);
        self.bytes(b": ");
    }
    fn end_object(&mut self) {
        self.end();
    }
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
