//! Python `repr()` of values, and Python's shortest float repr (also used by the JSON writer).

use super::dynamic::{Key, Value};
use std::fmt::Write;

/// Python's `repr(float)`: the shortest digits that round-trip, fixed notation for decimal exponents in
/// `-4 < e <= 16`, otherwise `1e-05` / `1.5e+16` style; `.0` added to integral values.
pub fn float_repr(f: f64) -> String {
    if f.is_nan() {
        return "NaN".into();
    }
    if f.is_infinite() {
        return if f > 0.0 { "Infinity".into() } else { "-Infinity".into() };
    }
    if f == 0.0 {
        return if f.is_sign_negative() { "-0.0".into() } else { "0.0".into() };
    }
    // Rust's `{:e}` prints the shortest round-trip digits: `d.ddde±X`.
    let sci = format!("{:e}", f.abs());
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    let decpt = exp + 1; // position of the decimal point after `decpt` digits
    let mut out = String::new();
    if f < 0.0 {
        out.push('-');
    }
    let n = digits.len() as i32;
    if decpt <= -4 || decpt > 16 {
        out.push_str(&digits[..1]);
        if n > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        let e = decpt - 1;
        let _ = write!(out, "e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
    } else if decpt <= 0 {
        out.push_str("0.");
        for _ in 0..(-decpt) {
            out.push('0');
        }
        out.push_str(&digits);
    } else if decpt >= n {
        out.push_str(&digits);
        for _ in 0..(decpt - n) {
            out.push('0');
        }
        out.push_str(".0");
    } else {
        let (a, b) = digits.split_at(decpt as usize);
        out.push_str(a);
        out.push('.');
        out.push_str(b);
    }
    out
}

/// Python's `repr(str)`.
pub fn str_repr(s: &str, out: &mut String) {
    let quote = if s.contains('\'') && !s.contains('"') { '"' } else { '\'' };
    out.push(quote);
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c == quote => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push(quote);
}

fn key_repr(k: &Key, out: &mut String) {
    match k {
        Key::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Key::Str(s) => str_repr(s, out),
    }
}

fn seq_repr(items: &[Value], open: &str, close: &str, out: &mut String) {
    out.push_str(open);
    for (i, v) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        write_repr(v, out);
    }
    out.push_str(close);
}

pub fn write_repr(v: &Value, out: &mut String) {
    match v {
        Value::None => out.push_str("None"),
        Value::Bool(true) => out.push_str("True"),
        Value::Bool(false) => out.push_str("False"),
        Value::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Value::BigInt(s) => out.push_str(s),
        Value::Float(f) => {
            let r = float_repr(*f);
            out.push_str(match r.as_str() {
                "NaN" => "nan",
                "Infinity" => "inf",
                "-Infinity" => "-inf",
                other => other,
            });
        }
        Value::Str(s) => str_repr(s, out),
        Value::List(items) => seq_repr(items, "[", "]", out),
        Value::Numbers(n) => seq_repr(&n.to_values(), "[", "]", out),
        Value::Tuple(items) if items.len() == 1 => {
            out.push('(');
            write_repr(&items[0], out);
            out.push_str(",)");
        }
        Value::Tuple(items) => seq_repr(items, "(", ")", out),
        Value::Set(items) if items.is_empty() => out.push_str("set()"),
        Value::Set(items) => seq_repr(items, "{", "}", out),
        Value::Dict(d) => {
            out.push('{');
            for (i, (k, v)) in d.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                key_repr(k, out);
                out.push_str(": ");
                write_repr(v, out);
            }
            out.push('}');
        }
        Value::Type(t) => {
            let _ = write!(out, "<class '{}'>", t.name());
        }
        Value::Object(o) => {
            let _ = write!(out, "<{}", o.qualname);
            for (k, v) in &o.fields {
                let _ = write!(out, " {k}=");
                write_repr(v, out);
            }
            out.push('>');
        }
        Value::Opaque(o) => out.push_str(&o.0.repr()),
    }
}

impl Value {
    /// Python `repr()` of the value.
    pub fn repr(&self) -> String {
        let mut s = String::new();
        write_repr(self, &mut s);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::dynamic::Dict;

    #[test]
    fn floats_print_like_python_repr() {
        let cases = [
            (0.1, "0.1"),
            (10.0, "10.0"),
            (1e-05, "1e-05"),
            (0.0001, "0.0001"),
            (1e16, "1e+16"),
            (1e15, "1000000000000000.0"),
            (123456789012345680.0, "1.2345678901234568e+17"),
            (-2.5, "-2.5"),
            (47.65285043333332, "47.65285043333332"),
            (1.5e300, "1.5e+300"),
            (5e-324, "5e-324"),
            (-0.0, "-0.0"),
            (f64::INFINITY, "Infinity"),
        ];
        for (f, want) in cases {
            assert_eq!(float_repr(f), want, "{f:e}");
        }
    }

    #[test]
    fn values_print_like_python_repr() {
        let mut d = Dict::new();
        d.insert(Key::Int(1), Value::str("it's"));
        d.insert(Key::Str("b".into()), Value::Tuple(vec![Value::Int(2)]));
        let v = Value::List(vec![Value::None, Value::Bool(true), Value::Float(1.0), Value::Dict(d)]);
        assert_eq!(v.repr(), r#"[None, True, 1.0, {1: "it's", 'b': (2,)}]"#);
        assert_eq!(Value::Set(vec![]).repr(), "set()");
    }
}
