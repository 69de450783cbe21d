//! A parser for the Python literals the released predictions use (`repr` of dicts of
//! strings, lists and tuples), into `serde_json::Value`. Hand-written because no kept
//! crate parses Python literals short of a whole Python parser; it accepts exactly what
//! `ast.literal_eval` would for these shapes: dicts, lists, tuples, single- or
//! double-quoted strings with backslash escapes, numbers, True/False/None.

use serde_json::{Map, Value};

#[derive(Debug, thiserror::Error, PartialEq)]
#[error("not a Python literal at byte {at}: {reason}")]
pub struct LiteralError {
    pub at: usize,
    pub reason: String,
}

/// Parses one Python literal; trailing whitespace is allowed, anything else is an error.
pub fn parse_python_literal(text: &str) -> Result<Value, LiteralError> {
    let mut p = Parser {
        s: text.as_bytes(),
        text,
        i: 0,
        depth: 0,
    };
    let v = p.value()?;
    p.ws();
    if p.i != p.s.len() {
        return Err(p.err("unexpected text after the literal"));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
    depth: usize,
}

const MAX_DEPTH: usize = 64;

impl Parser<'_> {
    fn err(&self, reason: &str) -> LiteralError {
        LiteralError {
            at: self.i,
            reason: reason.to_string(),
        }
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn value(&mut self) -> Result<Value, LiteralError> {
        self.ws();
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.err("nested too deeply"));
        }
        let v = match self.s.get(self.i) {
            None => Err(self.err("unexpected end")),
            Some(b'{') => self.dict(),
            Some(b'[') => self.seq(b']'),
            Some(b'(') => self.seq(b')'),
            Some(b'\'') | Some(b'"') => self.string().map(Value::String),
            Some(_) => self.word(),
        };
        self.depth -= 1;
        v
    }

    fn dict(&mut self) -> Result<Value, LiteralError> {
        self.i += 1;
        let mut map = Map::new();
        loop {
            self.ws();
            if self.s.get(self.i) == Some(&b'}') {
                self.i += 1;
                return Ok(Value::Object(map));
            }
            let key = match self.value()? {
                Value::String(s) => s,
                other => other.to_string(),
            };
            self.ws();
            if self.s.get(self.i) != Some(&b':') {
                return Err(self.err("expected ':' in a dict"));
            }
            self.i += 1;
            let v = self.value()?;
            map.insert(key, v);
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => self.i += 1,
                Some(b'}') => {}
                _ => return Err(self.err("expected ',' or '}' in a dict")),
            }
        }
    }

    fn seq(&mut self, close: u8) -> Result<Value, LiteralError> {
        self.i += 1;
        let mut items = Vec::new();
        loop {
            self.ws();
            if self.s.get(self.i) == Some(&close) {
                self.i += 1;
                return Ok(Value::Array(items));
            }
            items.push(self.value()?);
            self.ws();
            match self.s.get(self.i) {
                Some(b',') => self.i += 1,
                Some(c) if *c == close => {}
                _ => return Err(self.err("expected ',' or the end of a list")),
            }
        }
    }

    fn string(&mut self) -> Result<String, LiteralError> {
        let quote = self.s[self.i];
        self.i += 1;
        let mut out = String::new();
        loop {
            let Some(&c) = self.s.get(self.i) else {
                return Err(self.err("unterminated string"));
            };
            if c == quote {
                self.i += 1;
                return Ok(out);
            }
            if c == b'\\' {
                let Some(&e) = self.s.get(self.i + 1) else {
                    return Err(self.err("unterminated escape"));
                };
                out.push(match e {
                    b'n' => '\n',
                    b't' => '\t',
                    b'r' => '\r',
                    b'\\' => '\\',
                    b'\'' => '\'',
                    b'"' => '"',
                    _ => return Err(self.err("unsupported escape")),
                });
                self.i += 2;
                continue;
            }
            // Copy one UTF-8 character (names include CJK and Tamil script).
            let rest = &self.text[self.i..];
            let ch = rest.chars().next().ok_or_else(|| self.err("bad UTF-8"))?;
            out.push(ch);
            self.i += ch.len_utf8();
        }
    }

    fn word(&mut self) -> Result<Value, LiteralError> {
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || b"+-._".contains(&self.s[self.i]))
        {
            self.i += 1;
        }
        let w = &self.text[start..self.i];
        match w {
            "True" => Ok(Value::Bool(true)),
            "False" => Ok(Value::Bool(false)),
            "None" => Ok(Value::Null),
            _ => w
                .parse::<f64>()
                .ok()
                .and_then(serde_json::Number::from_f64)
                .map(Value::Number)
                .ok_or_else(|| LiteralError {
                    at: start,
                    reason: format!("unexpected {w:?}"),
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_the_released_shapes() {
        let v = parse_python_literal(r#"{'S': {'TOILET': 'LEFT'}, 'T': {"CHILDREN'SWARD": ('LEFT', 'STRAIGHT'), 'A\'B': ['X'], 'N': 1.5, 'B': True}}"#).unwrap();
        assert_eq!(v["S"]["TOILET"], "LEFT");
        assert_eq!(
            v["T"]["CHILDREN'SWARD"],
            serde_json::json!(["LEFT", "STRAIGHT"])
        );
        assert_eq!(v["T"]["A'B"], serde_json::json!(["X"]));
        assert_eq!(v["T"]["B"], true);
        assert!(parse_python_literal("{'S': {").is_err());
        assert!(parse_python_literal("{'S': 1} extra").is_err());
        assert!(parse_python_literal("").is_err());
    }

    proptest! {
        #[test]
        fn never_panics(text in ".{0,200}") {
            let _ = parse_python_literal(&text);
        }

        #[test]
        fn deep_nesting_is_an_error_not_a_stack_overflow(n in 65usize..5000) {
            prop_assert!(parse_python_literal(&"[".repeat(n)).is_err());
        }
    }
}
