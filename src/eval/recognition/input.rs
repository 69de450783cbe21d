//! Reading the paper's files into signs to score: the ground-truth annotations and the
//! released predictions (Python-literal answers or JSON), normalised by rule 2 of the
//! module above, every problem with an item reported rather than skipped.

use super::{CueMap, NormDirection};
use crate::pyliteral::parse_python_literal;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

/// Ground truth of one sign.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GroundTruthSign {
    pub text: CueMap,
    pub symbol: CueMap,
    pub mixed: CueMap,
    /// The `mixed` keys as written in the file (not normalised, none dropped): the
    /// original overall rule counts and looks up these.
    pub mixed_raw_keys: Vec<String>,
}

pub(super) fn raw_keys(v: Option<&Value>) -> Vec<String> {
    v.and_then(Value::as_object)
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default()
}

/// A parser's answer for one sign.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PredictedSign {
    pub text: CueMap,
    pub symbol: CueMap,
}

/// A problem with one input item, reported with a count, never skipped silently.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ItemProblem {
    pub item: String,
    pub problem: String,
}

pub(super) fn normalize_name(name: &str) -> String {
    name.to_uppercase().replace(' ', "")
}

pub(super) fn direction_of(v: &Value) -> Option<NormDirection> {
    match v {
        Value::String(s) => Some(NormDirection::One(normalize_name(s))),
        Value::Array(items) => {
            let mut labels: Vec<String> = items
                .iter()
                .map(|x| x.as_str().map(normalize_name))
                .collect::<Option<_>>()?;
            labels.sort();
            Some(NormDirection::Many(labels))
        }
        _ => None,
    }
}

pub(super) fn dropped(d: &NormDirection, strict: bool) -> bool {
    let hit = |s: &String| s.contains("AND") || (!strict && s.contains("DOWN"));
    match d {
        NormDirection::One(s) => hit(s),
        NormDirection::Many(v) => v.iter().any(hit),
    }
}

/// Normalises a `{place: direction}` object; entries that cannot be read become problems.
pub(super) fn cue_map(
    v: Option<&Value>,
    strict: bool,
    item: &str,
    problems: &mut Vec<ItemProblem>,
) -> CueMap {
    let mut out = CueMap::default();
    let Some(v) = v else { return out };
    let Some(obj) = v.as_object() else {
        if !v.is_null() {
            problems.push(ItemProblem {
                item: item.to_string(),
                problem: format!("expected a {{place: direction}} object, found {v}"),
            });
        }
        return out;
    };
    // Where each name already is in `out`: an answer of 200,000 cues was a quadratic
    // search with `CueMap::insert`.
    let mut at: std::collections::HashMap<String, usize> = Default::default();
    for (place, dir) in obj {
        match direction_of(dir) {
            Some(d) if dropped(&d, strict) => {}
            Some(d) => {
                let name = normalize_name(place);
                match at.get(&name) {
                    Some(&i) => out.0[i].1 = d,
                    None => {
                        at.insert(name.clone(), out.0.len());
                        out.0.push((name, d));
                    }
                }
            }
            None => problems.push(ItemProblem {
                item: item.to_string(),
                problem: format!("direction of {place:?} is not a label or list of labels: {dir}"),
            }),
        }
    }
    out
}

/// Ground-truth directions that are no direction label (`"sideways"`): a problem each,
/// not a label no answer can match. Compound labels (`... AND ...`) are the annotators'
/// and are dropped by rule 2, so they pass here.
fn unknown_labels(v: Option<&Value>, item: &str, problems: &mut Vec<ItemProblem>) {
    let Some(obj) = v.and_then(Value::as_object) else {
        return;
    };
    for (place, dir) in obj {
        let labels: Vec<&str> = match dir {
            Value::String(s) => vec![s.as_str()],
            Value::Array(items) => items.iter().filter_map(Value::as_str).collect(),
            _ => continue,
        };
        for label in labels {
            let known = crate::cue::Direction::parse(label).is_ok()
                || normalize_name(label).contains("AND");
            if !known {
                problems.push(ItemProblem {
                    item: item.to_string(),
                    problem: format!(
                        "direction {label:?} of {place:?} is no direction label (straight, left, right, locational, ...)"
                    ),
                });
            }
        }
    }
}

/// Reads the ground-truth file: crop key -> sign, for signs with cues.
pub fn load_ground_truth(
    json: &Value,
    strict: bool,
    problems: &mut Vec<ItemProblem>,
) -> BTreeMap<String, (GroundTruthSign, Value)> {
    let mut out = BTreeMap::new();
    let Some(images) = json.as_array() else {
        problems.push(ItemProblem {
            item: "ground truth".into(),
            problem: "expected a list of images".into(),
        });
        return out;
    };
    for (i, image) in images.iter().enumerate() {
        let Some(path) = image.get("imagePath").and_then(Value::as_str) else {
            problems.push(ItemProblem {
                item: format!("image #{i}"),
                problem: "missing imagePath".into(),
            });
            continue;
        };
        let stem = path.rsplit_once('.').map_or(path, |(s, _)| s);
        for (j, ann) in image
            .get("annotation")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
        {
            let key = format!("{stem}_{j}");
            let has_cues = ["text labels", "symbol labels", "mixed"].iter().any(|f| {
                ann.get(*f)
                    .and_then(Value::as_object)
                    .is_some_and(|o| !o.is_empty())
            });
            if !has_cues {
                continue;
            }
            for field in ["text labels", "symbol labels", "mixed"] {
                unknown_labels(ann.get(field), &key, problems);
            }
            let sign = GroundTruthSign {
                text: cue_map(ann.get("text labels"), strict, &key, problems),
                symbol: cue_map(ann.get("symbol labels"), strict, &key, problems),
                mixed: cue_map(ann.get("mixed"), strict, &key, problems),
                mixed_raw_keys: raw_keys(ann.get("mixed")),
            };
            out.insert(
                key,
                (sign, ann.get("boundingBox").cloned().unwrap_or(Value::Null)),
            );
        }
    }
    out
}

/// A `{'S': {...}, 'T': {...}}` answer, as a Python-literal string or a JSON object.
pub fn predicted_sign(
    v: &Value,
    strict: bool,
    item: &str,
    problems: &mut Vec<ItemProblem>,
) -> Option<PredictedSign> {
    let parsed;
    let obj = match v {
        Value::String(s) => match parse_python_literal(s) {
            Ok(p) => {
                parsed = p;
                &parsed
            }
            Err(e) => {
                problems.push(ItemProblem {
                    item: item.to_string(),
                    problem: format!("unparsable answer: {e}"),
                });
                return None;
            }
        },
        other => other,
    };
    if !obj.is_object() {
        problems.push(ItemProblem {
            item: item.to_string(),
            problem: "answer is not a dict".into(),
        });
        return None;
    }
    Some(PredictedSign {
        text: cue_map(obj.get("T"), strict, item, problems),
        symbol: cue_map(obj.get("S"), strict, item, problems),
    })
}

/// Reads predictions: the released list (`frame_path`, `voted response`) or signnav's
/// readings (`{"<crop key>": [cue, ...]}`, labels `text`/`symbol`).
pub fn load_predictions(
    json: &Value,
    strict: bool,
    problems: &mut Vec<ItemProblem>,
) -> BTreeMap<String, PredictedSign> {
    let mut out = BTreeMap::new();
    match json {
        Value::Array(entries) => {
            for (i, e) in entries.iter().enumerate() {
                let Some(path) = e.get("frame_path").and_then(Value::as_str) else {
                    problems.push(ItemProblem {
                        item: format!("prediction #{i}"),
                        problem: "missing frame_path".into(),
                    });
                    continue;
                };
                let base = path.rsplit('/').next().unwrap_or(path);
                let key = base.rsplit_once('.').map_or(base, |(s, _)| s).to_string();
                let Some(answer) = e.get("voted response") else {
                    problems.push(ItemProblem {
                        item: key,
                        problem: "missing voted response".into(),
                    });
                    continue;
                };
                if let Some(p) = predicted_sign(answer, strict, &key, problems) {
                    out.insert(key, p);
                }
            }
        }
        Value::Object(readings) => {
            for (key, cues) in readings {
                let mut p = PredictedSign::default();
                for (i, c) in cues.as_array().into_iter().flatten().enumerate() {
                    match serde_json::from_value::<crate::cue::Cue>(c.clone()) {
                        Ok(cue) => {
                            let dirs: Vec<String> =
                                cue.dir.iter().map(|d| d.label().to_string()).collect();
                            let d = if dirs.len() == 1 {
                                Value::from(dirs[0].clone())
                            } else {
                                Value::from(dirs)
                            };
                            let Some(d) = direction_of(&d).filter(|d| !dropped(d, strict)) else {
                                continue;
                            };
                            let map = if cue.label == crate::cue::Label::Text {
                                &mut p.text
                            } else {
                                &mut p.symbol
                            };
                            map.insert(normalize_name(&cue.place), d);
                        }
                        Err(e) => problems.push(ItemProblem {
                            item: format!("{key} cue {i}"),
                            problem: e.to_string(),
                        }),
                    }
                }
                out.insert(key.clone(), p);
            }
        }
        _ => problems.push(ItemProblem {
            item: "predictions".into(),
            problem: "expected a list or an object".into(),
        }),
    }
    out
}
