//! Turning a VLM's answer text into cues. Models answer in many shapes: bare JSON, JSON in a
//! Markdown code fence, Python dict literals with single quotes (as in the released Gemini
//! outputs), JSON followed or preceded by prose, one direction or a list of them. Anything
//! that cannot be read becomes an error on the reading; nothing here panics.

use crate::cue::{Cue, Direction, Directions, Label};
use crate::pyliteral::parse_python_literal;
use serde_json::Value;

/// The cues read from one answer, with what was wrong with it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParsedAnswer {
    pub cues: Vec<Cue>,
    pub errors: Vec<String>,
}

impl ParsedAnswer {
    /// Whether the answer could not be read as a sign reading at all (as opposed to a
    /// reading with some bad cues).
    pub fn is_unreadable(&self) -> bool {
        self.cues.is_empty() && !self.errors.is_empty()
    }
}

/// Parses one answer. Accepted structures (after unwrapping fences and prose):
/// `{"text": {PLACE: DIR | [DIR...]}, "symbol": {...}}`, the same with keys `T`/`S` (the
/// released format) in any case, or signnav's reading JSON (a list of
/// `{"place", "label", "dir"}` objects, or an object with such a `cues` list).
pub fn parse_answer(text: &str) -> ParsedAnswer {
    let mut parsed = ParsedAnswer::default();
    let trimmed = text.trim();
    if trimmed.is_empty() {
        parsed.errors.push("empty answer".to_string());
        return parsed;
    }
    if trimmed.len() > MAX_ANSWER_BYTES {
        parsed.errors.push(format!(
            "the answer is {} bytes, over the {MAX_ANSWER_BYTES} a sign reading can need; not parsed",
            trimmed.len()
        ));
        return parsed;
    }
    let Some(value) = structured_value(trimmed) else {
        parsed.errors.push(format!(
            "no JSON or dict literal in the answer: {}",
            excerpt(trimmed)
        ));
        return parsed;
    };
    read_value(&value, &mut parsed);
    if parsed.cues.is_empty() && parsed.errors.is_empty() {
        // A well-formed answer naming no places is a real (if useless) reading; say so, so
        // a report can tell it from a misread.
        parsed.errors.push("the answer names no places".to_string());
    }
    parsed
}

/// Longest answer parsed: a sign's reading is a few hundred bytes, and a bounded input
/// keeps parsing time bounded (each candidate start is one linear scan).
pub const MAX_ANSWER_BYTES: usize = 64 * 1024;
/// Opening brackets tried as the start of the answer's structure: prose before an answer
/// has a few; thousands mean garbage, and trying each would be quadratic.
const MAX_CANDIDATE_STARTS: usize = 16;
/// Cues kept from one answer (a real sign lists at most a few dozen places).
pub const MAX_CUES_PER_ANSWER: usize = 128;

/// The first structured value found in the text: inside a code fence if there is one,
/// else the first balanced `{...}` or `[...]`, as JSON or else as a Python literal.
pub fn structured_value(text: &str) -> Option<Value> {
    let mut candidates: Vec<&str> = Vec::new();
    if let Some(fenced) = fenced_block(text) {
        candidates.push(fenced);
    }
    candidates.push(text);
    for candidate in candidates {
        let candidate = candidate.trim();
        if let Some(v) = parse_structured(candidate) {
            return Some(v);
        }
        let mut from = 0;
        let mut tried = 0;
        // Try each opening bracket in turn: prose before the answer may contain brackets.
        while let Some(offset) = candidate[from..].find(['{', '[']) {
            tried += 1;
            if tried > MAX_CANDIDATE_STARTS {
                break;
            }
            let start = from + offset;
            if let Some(end) = balanced_end(candidate, start) {
                if let Some(v) = parse_structured(&candidate[start..end]) {
                    return Some(v);
                }
            }
            from = start + 1;
        }
    }
    None
}

fn parse_structured(s: &str) -> Option<Value> {
    if let Ok(v) = serde_json::from_str::<Value>(s) {
        if v.is_object() || v.is_array() {
            return Some(v);
        }
    }
    match parse_python_literal(s) {
        Ok(v) if v.is_object() || v.is_array() => Some(v),
        _ => None,
    }
}

/// The contents of the first ``` fence (with or without a language tag).
fn fenced_block(text: &str) -> Option<&str> {
    let start = text.find("```")?;
    let after = &text[start + 3..];
    let body_start = after.find('\n').map(|i| i + 1).unwrap_or(0);
    let body = &after[body_start..];
    let end = body.find("```").unwrap_or(body.len());
    Some(&body[..end])
}

/// Byte index just past the bracket that closes the one at `start`, skipping brackets
/// inside single- or double-quoted strings.
fn balanced_end(s: &str, start: usize) -> Option<usize> {
    let bytes = s.as_bytes();
    let mut depth = 0usize;
    let mut quote: Option<u8> = None;
    let mut escaped = false;
    for (i, &b) in bytes.iter().enumerate().skip(start) {
        if let Some(q) = quote {
            if escaped {
                escaped = false;
            } else if b == b'\\' {
                escaped = true;
            } else if b == q {
                quote = None;
            }
            continue;
        }
        match b {
            b'"' | b'\'' => quote = Some(b),
            b'{' | b'[' => depth += 1,
            b'}' | b']' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return Some(i + 1);
                }
            }
            _ => {}
        }
    }
    None
}

fn read_value(value: &Value, parsed: &mut ParsedAnswer) {
    match value {
        Value::Array(items) => read_cue_list(items, parsed),
        Value::Object(map) => {
            if let Some(Value::Array(items)) = map.get("cues") {
                read_cue_list(items, parsed);
                return;
            }
            let mut known_group = false;
            for (key, group) in map {
                let label = match key.trim().to_ascii_lowercase().as_str() {
                    "t" | "text" | "texts" => Label::Text,
                    "s" | "symbol" | "symbols" => Label::Symbol,
                    other => {
                        parsed
                            .errors
                            .push(format!("unknown group {other:?} (expected text or symbol)"));
                        continue;
                    }
                };
                known_group = true;
                match group {
                    Value::Object(places) => {
                        for (place, dir) in places {
                            push_cue(place, label, dir, parsed);
                        }
                    }
                    Value::Null => {}
                    other => parsed.errors.push(format!(
                        "group {key:?} is {} instead of an object of places",
                        kind_of(other)
                    )),
                }
            }
            if !known_group && parsed.errors.is_empty() {
                parsed
                    .errors
                    .push("the answer has no text or symbol group".to_string());
            }
        }
        other => parsed.errors.push(format!(
            "the answer is {} instead of an object",
            kind_of(other)
        )),
    }
}

fn read_cue_list(items: &[Value], parsed: &mut ParsedAnswer) {
    for item in items {
        let (Some(place), Some(dir)) = (item.get("place").and_then(Value::as_str), item.get("dir"))
        else {
            parsed.errors.push(format!(
                "cue without place or dir: {}",
                excerpt(&item.to_string())
            ));
            continue;
        };
        let label = match item.get("label").and_then(Value::as_str) {
            Some(l) if l.eq_ignore_ascii_case("symbol") => Label::Symbol,
            Some(l) if l.eq_ignore_ascii_case("text") => Label::Text,
            None => Label::Text,
            Some(other) => {
                parsed
                    .errors
                    .push(format!("cue {place:?} has unknown label {other:?}"));
                continue;
            }
        };
        push_cue(place, label, dir, parsed);
    }
}

fn push_cue(place: &str, label: Label, dir: &Value, parsed: &mut ParsedAnswer) {
    if parsed.cues.len() >= MAX_CUES_PER_ANSWER {
        if parsed.cues.len() == MAX_CUES_PER_ANSWER
            && !parsed.errors.iter().any(|e| e.starts_with("more than"))
        {
            parsed.errors.push(format!(
                "more than {MAX_CUES_PER_ANSWER} cues in one answer; the rest ignored"
            ));
        }
        return;
    }
    let place = place.trim();
    if place.is_empty() {
        parsed
            .errors
            .push("a cue with an empty place name".to_string());
        return;
    }
    let labels: Vec<&Value> = match dir {
        Value::Array(items) => items.iter().collect(),
        one => vec![one],
    };
    let mut directions = Vec::new();
    let errors_before = parsed.errors.len();
    for l in labels {
        match l.as_str().map(Direction::parse) {
            Some(Ok(d)) => {
                if !directions.contains(&d) {
                    directions.push(d);
                }
            }
            Some(Err(e)) => parsed.errors.push(format!("place {place:?}: {e}")),
            None => parsed.errors.push(format!(
                "place {place:?}: direction is {}, not a label",
                kind_of(l)
            )),
        }
    }
    if directions.is_empty() {
        if parsed.errors.len() == errors_before {
            parsed
                .errors
                .push(format!("place {place:?} has no direction"));
        }
        return;
    }
    parsed.cues.push(Cue {
        place: place.to_string(),
        label,
        dir: Directions(directions),
    });
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

fn excerpt(s: &str) -> String {
    let mut out: String = s.chars().take(80).collect();
    if s.chars().count() > 80 {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cue(place: &str, label: Label, dirs: &[Direction]) -> Cue {
        Cue {
            place: place.to_string(),
            label,
            dir: Directions(dirs.to_vec()),
        }
    }

    #[test]
    fn reads_the_released_python_dict_format() {
        let p = parse_answer("{'S': {'TOILET': 'LEFT'}, 'T': {'TOWER B': ['STRAIGHT', 'RIGHT']}}");
        assert!(p.errors.is_empty(), "{:?}", p.errors);
        assert_eq!(
            p.cues,
            vec![
                cue("TOILET", Label::Symbol, &[Direction::Left]),
                cue(
                    "TOWER B",
                    Label::Text,
                    &[Direction::Straight, Direction::Right]
                ),
            ]
        );
    }

    #[test]
    fn reads_json_in_a_fence_with_prose_around_it() {
        let text = "Sure! Here is the reading:\n```json\n{\"text\": {\"Exit A\": \"straight-left\"}, \"symbol\": {}}\n```\nLet me know {if} you need more.";
        let p = parse_answer(text);
        assert_eq!(
            p.cues,
            vec![cue("Exit A", Label::Text, &[Direction::StraightLeft])]
        );
        assert!(p.errors.is_empty());
    }

    #[test]
    fn reads_json_followed_by_prose_without_a_fence() {
        let p = parse_answer("{\"text\": {\"RADIOLOGY\": \"back right\"}} (the arrow is faint)");
        assert_eq!(
            p.cues,
            vec![cue("RADIOLOGY", Label::Text, &[Direction::BackRight])]
        );
    }

    #[test]
    fn reads_signnav_reading_json() {
        let p = parse_answer(r#"[{"place": "LIFT", "label": "symbol", "dir": "up"}]"#);
        assert_eq!(p.cues, vec![cue("LIFT", Label::Symbol, &[Direction::Up])]);
    }

    #[test]
    fn unknown_directions_and_empty_answers_are_errors_not_cues() {
        let p = parse_answer("{'T': {'A': 'SIDEWAYS', 'B': 'LEFT'}}");
        assert_eq!(p.cues, vec![cue("B", Label::Text, &[Direction::Left])]);
        assert_eq!(p.errors.len(), 1);
        assert!(p.errors[0].contains("SIDEWAYS"), "{:?}", p.errors);
        assert!(parse_answer("   ").is_unreadable());
        assert!(parse_answer("I cannot read this sign.").is_unreadable());
        assert!(parse_answer("{'T': {}, 'S': {}}").is_unreadable());
    }
}
