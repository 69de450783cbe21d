//! The types of a feature's metadata, checked as the floor plan is read: a value of the
//! wrong type (`"level": 0.5`, `"name": 123`, `"aliases": "Lobby"`) is a problem with the
//! feature named, never a field silently truncated or left out (a place dropped from the
//! plan without a word). Values are quoted in messages at most [`MAX_QUOTED_CHARS`] long.

use serde_json::Value;

/// Longest quoted value in a message: a megabyte-long field must not make a megabyte line.
pub const MAX_QUOTED_CHARS: usize = 200;
/// Largest edge `cost`: costs are summed along paths, and a path of 1e308-cost edges is
/// infinite (100,000 km is longer than any building's corridor).
pub const MAX_EDGE_COST_M: f64 = 1e8;

/// `v` as JSON, cut at [`MAX_QUOTED_CHARS`] characters.
pub fn shown(v: &Value) -> String {
    let text = v.to_string();
    if text.chars().count() <= MAX_QUOTED_CHARS {
        return text;
    }
    let cut: String = text.chars().take(MAX_QUOTED_CHARS).collect();
    format!("{cut}... ({} characters)", text.chars().count())
}

/// What is wrong with the types in `properties.metadata`, one line each.
pub fn metadata_problems(meta: &Value) -> Vec<String> {
    let mut problems = Vec::new();
    let Some(fields) = meta.as_object() else {
        if !meta.is_null() {
            problems.push(format!(
                "`properties.metadata` must be an object, found {}",
                shown(meta)
            ));
        }
        return problems;
    };
    let present = |key: &str| fields.get(key).filter(|v| !v.is_null());
    if let Some(v) = present("level") {
        if v.as_i64().is_none() {
            problems.push(format!(
                "`metadata.level` must be a whole floor number, found {}",
                shown(v)
            ));
        }
    }
    for key in ["name", "category", "type", "kind"] {
        if let Some(v) = present(key) {
            if !v.is_string() {
                problems.push(format!(
                    "`metadata.{key}` must be a string, found {}",
                    shown(v)
                ));
            }
        }
    }
    if let Some(v) = present("aliases") {
        let names = v.as_array().is_some_and(|a| a.iter().all(Value::is_string));
        if !names {
            problems.push(format!(
                "`metadata.aliases` must be a list of names, found {}",
                shown(v)
            ));
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn wrong_types_are_named_and_right_ones_pass() {
        let ok = json!({"name": "Lobby", "level": -1, "aliases": ["Hall"], "category": "x"});
        assert!(metadata_problems(&ok).is_empty());
        assert!(metadata_problems(&Value::Null).is_empty());
        let bad = json!({"name": 123, "level": 0.5, "aliases": "Hall", "kind": []});
        let found = metadata_problems(&bad).join("\n");
        for key in [
            "metadata.name",
            "metadata.level",
            "metadata.aliases",
            "metadata.kind",
        ] {
            assert!(found.contains(key), "{found}");
        }
        assert_eq!(metadata_problems(&json!("x")).len(), 1);
    }

    #[test]
    fn long_values_are_cut_when_quoted() {
        let long = Value::String("x".repeat(1_000_000));
        let said = shown(&long);
        assert!(said.len() < 300, "{}", said.len());
        assert!(said.ends_with("(1000002 characters)"), "{said}");
    }
}
