//! Signage faults as seeded transformations of a floor plan (`signnav map perturb`, and
//! `bench --remove-signs ...`): the boards of real buildings go missing, point the wrong
//! way after a renovation, keep a place's old name, disagree with each other, or name
//! places that are gone. Each changed board records what was done to it
//! (`metadata.fault`), so a report can be checked against what the world lied about.
//!
//! The floor plan's graph and places stay true: only what the boards say changes, which
//! is what a robot reading them meets.

use crate::cue::PLANAR_DIRECTIONS;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::{json, Value};

/// The share of boards (or cues) each fault touches, 0 to 1.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SignageFaults {
    /// Boards taken down.
    pub remove_signs: f64,
    /// Cues whose arrow points another way (rotated by 90 to 180 degrees).
    pub wrong_cues: f64,
    /// Cues that keep a place's old name ("Tower B" printed as "Block B").
    pub stale_names: f64,
    /// Boards whose cues were swapped with another board's.
    pub swap_cues: f64,
    /// Boards with an extra cue naming a place the plan does not have.
    pub phantom_places: f64,
    /// Boards with a second board beside them that disagrees on every arrow.
    pub contradictory: f64,
    /// Boards partly hidden from below by something in front (30 to 60% of their
    /// height; rendered mode draws it, the simulated parsers read through it).
    pub occluded: f64,
}

/// A fault share that is not a share.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--{fault} must be a share from 0 to 1, got {share}")]
pub struct FaultShareError {
    /// The fault's flag name (`wrong-cues`).
    pub fault: &'static str,
    pub share: f64,
}

impl SignageFaults {
    /// Checks every share: finite, 0 to 1.
    pub fn validate(&self) -> Result<(), FaultShareError> {
        for (fault, share) in self.shares() {
            if !(share.is_finite() && (0.0..=1.0).contains(&share)) {
                return Err(FaultShareError { fault, share });
            }
        }
        Ok(())
    }

    pub fn is_none(&self) -> bool {
        self.shares().iter().all(|(_, v)| *v == 0.0)
    }

    fn shares(&self) -> [(&'static str, f64); 7] {
        [
            ("remove-signs", self.remove_signs),
            ("wrong-cues", self.wrong_cues),
            ("stale-names", self.stale_names),
            ("swap-cues", self.swap_cues),
            ("phantom-places", self.phantom_places),
            ("contradictory", self.contradictory),
            ("occluded", self.occluded),
        ]
    }

    /// The faults as `map perturb` flags (" --wrong-cues 0.3"; empty for none), for the
    /// commands that rerun an episode.
    pub fn flags(&self) -> String {
        self.shares()
            .iter()
            .filter(|(_, v)| *v > 0.0)
            .map(|(n, v)| format!(" --{n} {v}"))
            .collect()
    }

    /// A short label for tables ("wrong-cues 0.3"; "none").
    pub fn label(&self) -> String {
        let parts: Vec<String> = self
            .shares()
            .iter()
            .filter(|(_, v)| *v > 0.0)
            .map(|(n, v)| format!("{n} {v}"))
            .collect();
        if parts.is_empty() {
            "none".into()
        } else {
            parts.join(", ")
        }
    }
}

/// What a perturbation did, by fault.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PerturbSummary {
    pub signs_before: usize,
    pub removed: usize,
    pub wrong_cues: usize,
    pub stale_names: usize,
    pub swapped: usize,
    pub phantom_cues: usize,
    pub contradicting_signs_added: usize,
    pub occluded: usize,
}

/// Words that replace a place's main word on a stale board, as renovations rename things.
const STALE_WORDS: [&str; 6] = ["Block", "Wing", "Annex", "Hall", "Centre", "Building"];
/// Places no floor plan of ours has: what a board that outlived a closure names.
const PHANTOM_PLACES: [&str; 8] = [
    "Old Wing",
    "Records Office",
    "Chapel",
    "Staff Canteen",
    "Blood Bank",
    "Car Park 7",
    "Level 9 Lounge",
    "Gymnasium",
];

fn is_sign(feature: &Value) -> bool {
    feature
        .pointer("/properties/metadata/kind")
        .and_then(Value::as_str)
        == Some("sign")
}

/// Marks a board with a fault (kept in `metadata.fault`, a list).
fn mark(feature: &mut Value, fault: &str) {
    if let Some(meta) = feature
        .pointer_mut("/properties/metadata")
        .and_then(Value::as_object_mut)
    {
        let list = meta.entry("fault").or_insert_with(|| json!([]));
        if let Some(a) = list.as_array_mut() {
            if !a.iter().any(|f| f == fault) {
                a.push(json!(fault));
            }
        }
    }
}

fn cues_mut(feature: &mut Value) -> Option<&mut Vec<Value>> {
    feature
        .pointer_mut("/properties/metadata/cues")
        .and_then(Value::as_array_mut)
}

/// `count` distinct indices of `0..n` for a share, drawn by `rng`.
fn pick(rng: &mut ChaCha8Rng, n: usize, share: f64) -> Vec<usize> {
    let count = ((n as f64) * share).round() as usize;
    let mut all: Vec<usize> = (0..n).collect();
    all.shuffle(rng);
    all.truncate(count.min(n));
    all.sort_unstable();
    all
}

/// A planar direction label 90 to 180 degrees from `label` (or any planar one when the
/// label is not planar: a floor arrow, a list).
fn rotated_direction(rng: &mut ChaCha8Rng, label: &str) -> &'static str {
    let index = PLANAR_DIRECTIONS
        .iter()
        .position(|d| d.label() == label)
        .unwrap_or_else(|| rng.random_range(0..PLANAR_DIRECTIONS.len()));
    // 2, 3, 4, 5 or 6 sectors of 45 degrees away.
    let steps = rng.random_range(2..=6);
    PLANAR_DIRECTIONS[(index + steps) % PLANAR_DIRECTIONS.len()].label()
}

/// Applies `faults` to the boards of a GeoJSON floor plan, seeded: the same seed and
/// shares give the same file. The order is fixed (remove, swap, wrong, stale, phantom,
/// contradictory) so each share counts the boards as they are at that step.
pub fn perturb_geojson(
    original: &Value,
    faults: &SignageFaults,
    seed: u64,
) -> (Value, PerturbSummary) {
    let mut out = original.clone();
    let mut summary = PerturbSummary::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5157_4e41_4745);
    let Some(features) = out.get_mut("features").and_then(Value::as_array_mut) else {
        return (out, summary);
    };
    let sign_positions = |fs: &Vec<Value>| -> Vec<usize> {
        fs.iter()
            .enumerate()
            .filter(|(_, f)| is_sign(f))
            .map(|(i, _)| i)
            .collect()
    };
    let signs = sign_positions(features);
    summary.signs_before = signs.len();

    let removed: Vec<usize> = pick(&mut rng, signs.len(), faults.remove_signs)
        .into_iter()
        .map(|k| signs[k])
        .collect();
    summary.removed = removed.len();
    for &i in removed.iter().rev() {
        features.remove(i);
    }

    let signs = sign_positions(features);
    let mut swap = pick(&mut rng, signs.len(), faults.swap_cues);
    swap.shuffle(&mut rng);
    for pair in swap.chunks(2) {
        if let [a, b] = *pair {
            let (ia, ib) = (signs[a], signs[b]);
            let ca = features[ia].pointer("/properties/metadata/cues").cloned();
            let cb = features[ib].pointer("/properties/metadata/cues").cloned();
            if let (Some(ca), Some(cb)) = (ca, cb) {
                if let Some(c) = features[ia].pointer_mut("/properties/metadata/cues") {
                    *c = cb;
                }
                if let Some(c) = features[ib].pointer_mut("/properties/metadata/cues") {
                    *c = ca;
                }
                mark(&mut features[ia], "swapped_cues");
                mark(&mut features[ib], "swapped_cues");
                summary.swapped += 2;
            }
        }
    }

    // Cue-level faults: every cue of every board, in file order.
    let cue_refs: Vec<(usize, usize)> = signs
        .iter()
        .flat_map(|&i| {
            let n = features[i]
                .pointer("/properties/metadata/cues")
                .and_then(Value::as_array)
                .map_or(0, Vec::len);
            (0..n).map(move |c| (i, c))
        })
        .collect();
    for k in pick(&mut rng, cue_refs.len(), faults.wrong_cues) {
        let (i, c) = cue_refs[k];
        let label = features[i]
            .pointer(&format!("/properties/metadata/cues/{c}/dir"))
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        if label == "locational" {
            continue;
        }
        let new = rotated_direction(&mut rng, &label);
        if let Some(dir) = features[i].pointer_mut(&format!("/properties/metadata/cues/{c}/dir")) {
            *dir = json!(new);
            summary.wrong_cues += 1;
        }
        mark(&mut features[i], "wrong_cue");
    }
    for k in pick(&mut rng, cue_refs.len(), faults.stale_names) {
        let (i, c) = cue_refs[k];
        let pointer = format!("/properties/metadata/cues/{c}/place");
        let Some(name) = features[i].pointer(&pointer).and_then(Value::as_str) else {
            continue;
        };
        let stale = stale_name(&mut rng, name);
        if let Some(place) = features[i].pointer_mut(&pointer) {
            *place = json!(stale);
            summary.stale_names += 1;
        }
        mark(&mut features[i], "stale_name");
    }

    for k in pick(&mut rng, signs.len(), faults.phantom_places) {
        let i = signs[k];
        let name = PHANTOM_PLACES[rng.random_range(0..PHANTOM_PLACES.len())];
        let dir = PLANAR_DIRECTIONS[rng.random_range(0..PLANAR_DIRECTIONS.len())].label();
        if let Some(cues) = cues_mut(&mut features[i]) {
            cues.push(json!({"place": name.to_uppercase(), "label": "text", "dir": dir}));
            summary.phantom_cues += 1;
        }
        mark(&mut features[i], "phantom_place");
    }

    let max_id = features
        .iter()
        .filter_map(|f| f.pointer("/properties/id").and_then(Value::as_i64))
        .max()
        .unwrap_or(0);
    let mut next_id = (max_id / 1000 + 1) * 1000 + 900;
    let mut added = Vec::new();
    for k in pick(&mut rng, signs.len(), faults.contradictory) {
        let mut twin = features[signs[k]].clone();
        // Beside the original, 0.8 m along its face, disagreeing on every arrow.
        let facing = twin
            .pointer("/properties/metadata/facing_deg")
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
            .to_radians();
        if let Some(coords) = twin
            .pointer_mut("/geometry/coordinates")
            .and_then(Value::as_array_mut)
        {
            if let (Some(x), Some(y)) = (
                coords.first().and_then(Value::as_f64),
                coords.get(1).and_then(Value::as_f64),
            ) {
                coords[0] = json!(x - 0.8 * facing.sin());
                coords[1] = json!(y + 0.8 * facing.cos());
            }
        }
        if let Some(cues) = cues_mut(&mut twin) {
            for cue in cues.iter_mut() {
                let label = cue
                    .get("dir")
                    .and_then(Value::as_str)
                    .unwrap_or("")
                    .to_string();
                if label != "locational" {
                    cue["dir"] = json!(rotated_direction(&mut rng, &label));
                }
            }
        }
        if let Some(props) = twin.get_mut("properties").and_then(Value::as_object_mut) {
            props.insert("id".into(), json!(next_id));
            next_id += 1;
        }
        if let Some(meta) = twin
            .pointer_mut("/properties/metadata")
            .and_then(Value::as_object_mut)
        {
            meta.remove("reading");
            meta.insert("fault".into(), json!(["contradicts_neighbour"]));
        }
        mark(&mut features[signs[k]], "has_contradicting_neighbour");
        added.push(twin);
    }
    summary.contradicting_signs_added = added.len();
    features.extend(added);

    let signs = sign_positions(features);
    for k in pick(&mut rng, signs.len(), faults.occluded) {
        let i = signs[k];
        let share = (rng.random_range(0.3..0.6f64) * 100.0).round() / 100.0;
        if let Some(meta) = features[i]
            .pointer_mut("/properties/metadata")
            .and_then(Value::as_object_mut)
        {
            meta.insert("occlusion".into(), json!(share));
            summary.occluded += 1;
        }
        mark(&mut features[i], "occluded");
    }
    (out, summary)
}

/// The old name of a place: its main word replaced ("TOWER B" -> "BLOCK B"), keeping
/// identifiers and the case it was printed in.
fn stale_name(rng: &mut ChaCha8Rng, name: &str) -> String {
    let words: Vec<&str> = name.split_whitespace().collect();
    let main = words
        .iter()
        .enumerate()
        .filter(|(_, w)| w.len() > 2 && !w.chars().any(|c| c.is_ascii_digit()))
        .max_by_key(|(_, w)| w.len())
        .map(|(i, _)| i);
    let mut replacement = STALE_WORDS[rng.random_range(0..STALE_WORDS.len())].to_string();
    if name
        .chars()
        .filter(|c| c.is_alphabetic())
        .all(|c| c.is_uppercase())
    {
        replacement = replacement.to_uppercase();
    }
    match main {
        Some(i) if words[i].eq_ignore_ascii_case(&replacement) => format!("{name} {replacement}"),
        Some(i) => words
            .iter()
            .enumerate()
            .map(|(k, w)| if k == i { replacement.as_str() } else { w })
            .collect::<Vec<_>>()
            .join(" "),
        None => format!("{replacement} {name}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan_json() -> Value {
        serde_json::from_str(crate::floorplan::DEFAULT_MAP_GEOJSON).unwrap()
    }

    fn signs(v: &Value) -> Vec<&Value> {
        v["features"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|f| is_sign(f))
            .collect()
    }

    #[test]
    fn each_fault_touches_its_share_and_the_plan_still_loads() {
        let original = plan_json();
        let n = signs(&original).len();
        for (faults, check) in [
            (
                SignageFaults {
                    remove_signs: 0.5,
                    ..Default::default()
                },
                Box::new(move |s: &PerturbSummary, v: &Value| {
                    assert_eq!(s.removed, (n as f64 * 0.5).round() as usize);
                    assert_eq!(signs(v).len(), n - s.removed);
                }) as Box<dyn Fn(&PerturbSummary, &Value)>,
            ),
            (
                SignageFaults {
                    wrong_cues: 0.3,
                    ..Default::default()
                },
                Box::new(|s: &PerturbSummary, _: &Value| assert!(s.wrong_cues > 10)),
            ),
            (
                SignageFaults {
                    stale_names: 0.3,
                    ..Default::default()
                },
                Box::new(|s: &PerturbSummary, _: &Value| assert!(s.stale_names > 10)),
            ),
            (
                SignageFaults {
                    contradictory: 0.2,
                    ..Default::default()
                },
                Box::new(move |s: &PerturbSummary, v: &Value| {
                    assert_eq!(signs(v).len(), n + s.contradicting_signs_added);
                }),
            ),
            (
                SignageFaults {
                    occluded: 0.5,
                    ..Default::default()
                },
                Box::new(move |s: &PerturbSummary, v: &Value| {
                    assert_eq!(s.occluded, (n as f64 * 0.5).round() as usize);
                    let plan = crate::floorplan::parse_floor_plan(&v.to_string(), "p").unwrap();
                    let hidden = plan.signs.iter().filter(|s| s.occlusion >= 0.3).count();
                    assert_eq!(hidden, s.occluded);
                }),
            ),
            (
                SignageFaults {
                    swap_cues: 0.4,
                    phantom_places: 0.3,
                    ..Default::default()
                },
                Box::new(|s: &PerturbSummary, _: &Value| {
                    assert!(s.swapped >= 2 && s.phantom_cues >= 2)
                }),
            ),
        ] {
            let (out, summary) = perturb_geojson(&original, &faults, 7);
            check(&summary, &out);
            let (again, _) = perturb_geojson(&original, &faults, 7);
            assert_eq!(out, again, "not deterministic per seed");
            crate::floorplan::parse_floor_plan(&out.to_string(), "perturbed")
                .unwrap_or_else(|e| panic!("{faults:?}: {e}"));
        }
    }

    #[test]
    fn a_wrong_cue_points_elsewhere_and_a_stale_name_keeps_its_identifier() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for label in ["left", "right", "straight", "back-left"] {
            for _ in 0..20 {
                assert_ne!(rotated_direction(&mut rng, label), label);
            }
        }
        for _ in 0..20 {
            let stale = stale_name(&mut rng, "TOWER B");
            assert!(
                stale.ends_with(" B") && !stale.starts_with("TOWER"),
                "{stale}"
            );
        }
        assert!(stale_name(&mut rng, "Day Surgery").split(' ').count() == 2);
    }

    #[test]
    fn shares_outside_0_to_1_are_refused() {
        assert!(SignageFaults {
            wrong_cues: 1.5,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(SignageFaults {
            remove_signs: f64::NAN,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(SignageFaults::default().validate().is_ok());
        assert!(SignageFaults::default().is_none());
    }
}
