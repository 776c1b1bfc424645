//! Python literal parsing: `int()` for keys, `ast.literal_eval` for defaults, and RAFCON's string→type
//! conversion of default values (spec 1.4).

use super::data_type::DataType;
use super::dynamic::{Dict, Key, Value, parse_python_int};
use super::list_builder::ListBuilder;

/// Python's `float(s)`: decimal and exponent forms, `inf`, `nan`, underscores between digits.
fn parse_python_float(s: &str) -> Option<f64> {
    let t = s.trim();
    let lower = t.to_ascii_lowercase();
    let unsigned = lower.trim_start_matches(['+', '-']);
    if matches!(unsigned, "inf" | "infinity" | "nan") {
        let neg = lower.starts_with('-');
        let v = if unsigned == "nan" { f64::NAN } else { f64::INFINITY };
        return Some(if neg { -v } else { v });
    }
    if t.contains("__") || t.starts_with('_') || t.ends_with('_') {
        return None;
    }
    let cleaned: String = t.chars().filter(|&c| c != '_').collect();
    if cleaned.is_empty() || !cleaned.chars().all(|c| c.is_ascii_digit() || "+-.eE".contains(c)) {
        return None;
    }
    cleaned.parse().ok()
}

/// Python's `ast.literal_eval` for the literals that occur in defaults: numbers, strings, `True`/`False`/
/// `None`, lists, tuples, dicts and sets, with unary signs.
pub fn literal_eval(s: &str) -> Result<Value, LiteralError> {
    let mut p = Parser { s: s.as_bytes(), src: s, i: 0 };
    p.skip_ws();
    let v = p.expr_list(true).map_err(LiteralError::Syntax)?;
    p.skip_ws();
    if p.i != p.s.len() {
        return Err(LiteralError::Syntax(format!("invalid syntax at position {}", p.i)));
    }
    Ok(v)
}

/// Why a text is no Python literal ([`literal_eval`]) or gives no value of a port's type
/// ([`convert_default`]), in Python's words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LiteralError {
    #[error("{0}")]
    Syntax(String),
    #[error("can't convert '{text}' to type '{data_type}': {why}")]
    Conversion { text: String, data_type: String, why: String },
}

struct Parser<'a> {
    s: &'a [u8],
    src: &'a str,
    i: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.i < self.s.len() && matches!(self.s[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        self.skip_ws();
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    /// `a, b, c` at top level or inside parentheses is a tuple.
    fn expr_list(&mut self, allow_tuple: bool) -> Result<Value, String> {
        let first = self.atom()?;
        self.skip_ws();
        if !allow_tuple || self.peek() != Some(b',') {
            return Ok(first);
        }
        let mut items = vec![first];
        while self.eat(b',') {
            self.skip_ws();
            if self.peek().is_none() || self.peek() == Some(b')') {
                break;
            }
            items.push(self.atom()?);
        }
        Ok(Value::Tuple(items))
    }

    fn atom(&mut self) -> Result<Value, String> {
        self.skip_ws();
        let c = self.peek().ok_or("unexpected end of input")?;
        match c {
            b'[' => {
                self.i += 1;
                self.list()
            }
            b'(' => {
                self.i += 1;
                if self.eat(b')') {
                    return Ok(Value::Tuple(vec![]));
                }
                let v = self.expr_list(true)?;
                if !self.eat(b')') {
                    return Err("expected ')'".into());
                }
                Ok(v)
            }
            b'{' => {
                self.i += 1;
                self.brace()
            }
            b'\'' | b'"' => self.string(),
            b'-' | b'+' => {
                self.i += 1;
                let v = self.atom()?;
                let neg = c == b'-';
                match v {
                    Value::Int(i) => Ok(Value::Int(if neg { -i } else { i })),
                    Value::Float(f) => Ok(Value::Float(if neg { -f } else { f })),
                    Value::Bool(b) => Ok(Value::Int(if neg { -(b as i64) } else { b as i64 })),
                    _ => Err("malformed node or string".into()),
                }
            }
            b'0'..=b'9' | b'.' => self.number(),
            _ => self.name(),
        }
    }

    /// A list's items after `[`; a long list of numbers is kept packed.
    fn list(&mut self) -> Result<Value, String> {
        let mut b = ListBuilder::default();
        loop {
            if self.eat(b']') {
                break;
            }
            b.push(self.atom()?);
            if !self.eat(b',') {
                if self.eat(b']') {
                    break;
                }
                return Err("expected ',' or ']'".into());
            }
        }
        Ok(match b.finish() {
            Ok(n) => Value::Numbers(Box::new(n)),
            Err(items) => Value::List(items),
        })
    }

    fn brace(&mut self) -> Result<Value, String> {
        if self.eat(b'}') {
            return Ok(Value::Dict(Dict::new()));
        }
        let first = self.atom()?;
        if self.eat(b':') {
            let mut d = Dict::new();
            let v = self.atom()?;
            d.insert(to_key(first)?, v);
            loop {
                if self.eat(b'}') {
                    return Ok(Value::Dict(d));
                }
                if !self.eat(b',') {
                    return Err("expected ',' or '}'".into());
                }
                if self.eat(b'}') {
                    return Ok(Value::Dict(d));
                }
                let k = self.atom()?;
                if !self.eat(b':') {
                    return Err("expected ':'".into());
                }
                let v = self.atom()?;
                d.insert(to_key(k)?, v);
            }
        }
        let mut items = vec![first];
        loop {
            if self.eat(b'}') {
                return Ok(Value::Set(items));
            }
            if !self.eat(b',') {
                return Err("expected ',' or '}'".into());
            }
            if self.eat(b'}') {
                return Ok(Value::Set(items));
            }
            items.push(self.atom()?);
        }
    }

    fn string(&mut self) -> Result<Value, String> {
        let q = self.s[self.i];
        let triple = self.s[self.i..].starts_with(&[q, q, q]);
        self.i += if triple { 3 } else { 1 };
        let mut out = String::new();
        loop {
            let rest = &self.src[self.i..];
            let c = rest.chars().next().ok_or("unterminated string")?;
            if triple {
                if self.s[self.i..].starts_with(&[q, q, q]) {
                    self.i += 3;
                    break;
                }
            } else if c as u32 == q as u32 {
                self.i += 1;
                break;
            } else if c == '\n' {
                return Err("unterminated string".into());
            }
            if c == '\\' {
                self.i += 1;
                let e = self.src[self.i..].chars().next().ok_or("unterminated string")?;
                self.i += e.len_utf8();
                match e {
                    'n' => out.push('\n'),
                    't' => out.push('\t'),
                    'r' => out.push('\r'),
                    '0' => out.push('\0'),
                    '\\' => out.push('\\'),
                    '\'' => out.push('\''),
                    '"' => out.push('"'),
                    '\n' => {}
                    'x' | 'u' | 'U' => {
                        let n = match e {
                            'x' => 2,
                            'u' => 4,
                            _ => 8,
                        };
                        let hex = self.src.get(self.i..self.i + n).ok_or("truncated escape")?;
                        let code = u32::from_str_radix(hex, 16).map_err(|_| "invalid escape")?;
                        out.push(char::from_u32(code).ok_or("invalid escape")?);
                        self.i += n;
                    }
                    other => {
                        out.push('\\');
                        out.push(other);
                    }
                }
                continue;
            }
            out.push(c);
            self.i += c.len_utf8();
        }
        // Adjacent string literals concatenate.
        self.skip_ws();
        if matches!(self.peek(), Some(b'\'' | b'"'))
            && let Value::Str(more) = self.string()?
        {
            out.push_str(&more);
        }
        Ok(Value::Str(out))
    }

    fn number(&mut self) -> Result<Value, String> {
        let start = self.i;
        while self.i < self.s.len() && (self.s[self.i].is_ascii_alphanumeric() || b"._".contains(&self.s[self.i])) {
            // An exponent sign belongs to the number.
            if matches!(self.s[self.i], b'e' | b'E') && matches!(self.s.get(self.i + 1), Some(b'+' | b'-')) {
                self.i += 1;
            }
            self.i += 1;
        }
        let text = &self.src[start..self.i];
        if let Some(i) = parse_python_int(text) {
            return Ok(Value::Int(i));
        }
        if text.chars().all(|c| c.is_ascii_digit() || c == '_') {
            // Integral but beyond i64.
            return Ok(Value::BigInt(text.replace('_', "").into()));
        }
        parse_python_float(text).map(Value::Float).ok_or_else(|| format!("invalid number {text:?}"))
    }

    fn name(&mut self) -> Result<Value, String> {
        let start = self.i;
        while self.i < self.s.len() && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_') {
            self.i += 1;
        }
        match &self.src[start..self.i] {
            "True" => Ok(Value::Bool(true)),
            "False" => Ok(Value::Bool(false)),
            "None" => Ok(Value::None),
            "" => Err(format!("invalid syntax at position {start}")),
            other => Err(format!("malformed node or string: {other}")),
        }
    }
}

fn to_key(v: Value) -> Result<Key, String> {
    match v {
        Value::Int(i) => Ok(Key::Int(i)),
        Value::Bool(b) => Ok(Key::Int(b as i64)),
        Value::Str(s) => Ok(Key::Str(s)),
        other => Err(format!("unsupported dict key {}", other.repr())),
    }
}

/// Python truthiness.
fn truthy(v: &Value) -> bool {
    match v {
        Value::None => false,
        Value::Bool(b) => *b,
        Value::Int(i) => *i != 0,
        Value::BigInt(_) => true,
        Value::Float(f) => *f != 0.0,
        Value::Str(s) => !s.is_empty(),
        Value::List(x) | Value::Tuple(x) | Value::Set(x) => !x.is_empty(),
        Value::Dict(d) => !d.is_empty(),
        _ => true,
    }
}

/// RAFCON compat (spec 1.4): a *string* default (or library runtime value) is converted to the port type.
/// `"None"` becomes `None`; a `$name` global-variable reference stays a string; `str`/`NoneType` keep the
/// string; `int`/`float` parse; `bool` is the truthiness of the literal; `list`/`dict`/`tuple` must evaluate
/// to exactly that type; `object` evaluates if it can and keeps the string otherwise. Other classes are
/// constructed by Python from the string at run time, so the string is kept here.
pub fn convert_default(s: &str, ty: &DataType) -> Result<Value, LiteralError> {
    if s == "None" {
        return Ok(Value::None);
    }
    if s.len() > 1 && s.starts_with('$') {
        return Ok(Value::Str(s.to_string()));
    }
    let fail = |why: String| LiteralError::Conversion { text: s.to_string(), data_type: ty.name().to_string(), why };
    match ty.name() {
        "str" | "NoneType" | "unicode" => Ok(Value::Str(s.to_string())),
        "int" => match parse_python_int(s) {
            Some(i) => Ok(Value::Int(i)),
            None => Err(fail("invalid literal for int()".into())),
        },
        "float" => {
            parse_python_float(s).map(Value::Float).ok_or_else(|| fail("could not convert string to float".into()))
        }
        "bool" => literal_eval(s).map(|v| Value::Bool(truthy(&v))).map_err(|e| fail(e.to_string())),
        "list" | "dict" | "tuple" => {
            let v = literal_eval(s).map_err(|e| fail(e.to_string()))?;
            let ok = matches!(
                (ty.name(), &v),
                ("list", Value::List(_) | Value::Numbers(_)) | ("dict", Value::Dict(_)) | ("tuple", Value::Tuple(_))
            );
            if ok { Ok(v) } else { Err(fail(format!("invalid syntax: {s}"))) }
        }
        "object" => Ok(literal_eval(s).unwrap_or_else(|_| Value::Str(s.to_string()))),
        _ => Ok(Value::Str(s.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_int_accepts_what_int_accepts() {
        assert_eq!(parse_python_int("42"), Some(42));
        assert_eq!(parse_python_int("-2"), Some(-2));
        assert_eq!(parse_python_int(" 7 "), Some(7));
        assert_eq!(parse_python_int("007"), Some(7));
        assert_eq!(parse_python_int("1_000"), Some(1000));
        assert_eq!(parse_python_int("1__0"), None);
        assert_eq!(parse_python_int("_1"), None);
        assert_eq!(parse_python_int("outcome0"), None);
        assert_eq!(parse_python_int(""), None);
        assert_eq!(parse_python_int("-"), None);
        assert_eq!(parse_python_int("99999999999999999999"), None);
    }

    #[test]
    fn literal_eval_reads_python_literals() {
        assert_eq!(literal_eval("[1, 2.5, 'a', None]").unwrap().repr(), "[1, 2.5, 'a', None]");
        assert_eq!(literal_eval("(1,)").unwrap(), Value::Tuple(vec![Value::Int(1)]));
        assert_eq!(literal_eval("1, 2").unwrap(), Value::Tuple(vec![Value::Int(1), Value::Int(2)]));
        assert_eq!(literal_eval("{1: 'x', 'k': [True]}").unwrap().repr(), "{1: 'x', 'k': [True]}");
        assert_eq!(literal_eval("-3").unwrap(), Value::Int(-3));
        assert_eq!(literal_eval("{1, 2}").unwrap(), Value::Set(vec![Value::Int(1), Value::Int(2)]));
        assert!(matches!(literal_eval("os.system('x')"), Err(LiteralError::Syntax(_))));
        assert!(matches!(literal_eval("[1,"), Err(LiteralError::Syntax(_))));
    }

    #[test]
    fn string_defaults_are_converted_to_the_port_type() {
        let t = DataType::new;
        assert_eq!(convert_default("5", &t("int")), Ok(Value::Int(5)));
        assert_eq!(convert_default("2.5", &t("float")), Ok(Value::Float(2.5)));
        assert_eq!(convert_default("False", &t("bool")), Ok(Value::Bool(false)));
        assert_eq!(convert_default("0", &t("bool")), Ok(Value::Bool(false)));
        assert_eq!(convert_default("1", &t("bool")), Ok(Value::Bool(true)));
        assert_eq!(convert_default("None", &t("int")), Ok(Value::None));
        assert_eq!(convert_default("None", &t("str")), Ok(Value::None));
        assert_eq!(convert_default("$count", &t("int")), Ok(Value::str("$count")));
        assert_eq!(convert_default("hello", &t("str")), Ok(Value::str("hello")));
        assert_eq!(convert_default("hello", &t("object")), Ok(Value::str("hello")));
        assert_eq!(convert_default("[1]", &t("object")), Ok(Value::List(vec![Value::Int(1)])));
        assert!(matches!(convert_default("abc", &t("int")), Err(LiteralError::Conversion { .. })));
        assert!(matches!(convert_default("(1, 2)", &t("list")), Err(LiteralError::Conversion { .. })));
        assert!(matches!(convert_default("[", &t("list")), Err(LiteralError::Conversion { .. })));
    }
}
