//! The noisy perception model: a parser's errors, sampled as real ones fall (dropped
//! lines, misread arrows, garbled names, invented lines), growing with view angle and
//! distance, at rates calibrated from a VLM's released answers
//! (`fixtures/perception/gemini-2.0-flash.json`, `signnav eval calibrate`) or set by hand.

use super::perception::{ModelError, PerceptionModel, ReadError, ViewGeometry};
use crate::cue::{Cue, Direction, Directions, Label, PLANAR_DIRECTIONS};
use crate::floorplan::SignFeature;
use crate::world::SignReading;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Per-cue error rates of one kind of cue (text or symbol).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CueErrorRates {
    /// The cue is missing from the reading.
    pub drop_rate: f64,
    /// The direction is read wrong.
    pub wrong_direction_rate: f64,
    /// The name is garbled (OCR-like edits or truncation).
    pub name_corruption_rate: f64,
}

/// Error rates of [`NoisyPerception`] for a head-on, close reading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseRates {
    /// Real parsers' errors cluster on hard boards: this share of readings is fully
    /// right, and the per-cue rates below apply to the others.
    #[serde(default)]
    pub perfect_reading_rate: f64,
    pub text: CueErrorRates,
    pub symbol: CueErrorRates,
    /// Per sign: the chance of each of up to two invented cues.
    pub hallucination_rate: f64,
    /// Rates grow by `1 + oblique_gain * (view_angle / 75 deg)^2`...
    pub oblique_gain: f64,
    /// ...and by `1 + distance_gain * (distance / 30 m)^2`.
    pub distance_gain: f64,
    /// Where a direction is misread, what it is read as (rows sum to 1); directions
    /// without a row use a generic confusion (mostly a neighbouring sector).
    #[serde(default)]
    pub direction_confusion: BTreeMap<Direction, BTreeMap<Direction, f64>>,
    /// Where the numbers come from.
    #[serde(default)]
    pub source: Option<String>,
}

/// The model calibrated from Gemini-2.0-Flash's released answers (`signnav eval calibrate`).
pub const GEMINI_MODEL_JSON: &str = include_str!("../../fixtures/perception/gemini-2.0-flash.json");

impl NoiseRates {
    /// Hand-set rates: a head-on read of a 5-6 cue board is fully right about 45% of the
    /// time. The gains for angle and distance are not in the released data.
    pub fn uncalibrated() -> Self {
        let rates = CueErrorRates {
            drop_rate: 0.05,
            wrong_direction_rate: 0.05,
            name_corruption_rate: 0.03,
        };
        NoiseRates {
            perfect_reading_rate: 0.0,
            text: rates.clone(),
            symbol: rates,
            hallucination_rate: 0.05,
            oblique_gain: 2.0,
            distance_gain: 1.5,
            direction_confusion: BTreeMap::new(),
            source: None,
        }
    }

    /// A model as `signnav eval calibrate --out` writes it, every rate checked to be a
    /// share (0 to 1; each confusion row summing to at most 1) and each gain a number from
    /// 0 to 100.
    pub fn from_json(text: &str, name: &str) -> Result<NoiseRates, ModelError> {
        let bad = |message: String| ModelError::BadModel {
            name: name.to_string(),
            message,
        };
        let rates: NoiseRates = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let share = |what: &str, v: f64| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(bad(format!("{what} is {v}, not a share from 0 to 1")))
            }
        };
        share("perfect_reading_rate", rates.perfect_reading_rate)?;
        share("hallucination_rate", rates.hallucination_rate)?;
        for (kind, r) in [("text", &rates.text), ("symbol", &rates.symbol)] {
            share(&format!("{kind}.drop_rate"), r.drop_rate)?;
            share(
                &format!("{kind}.wrong_direction_rate"),
                r.wrong_direction_rate,
            )?;
            share(
                &format!("{kind}.name_corruption_rate"),
                r.name_corruption_rate,
            )?;
        }
        for (what, v) in [
            ("oblique_gain", rates.oblique_gain),
            ("distance_gain", rates.distance_gain),
        ] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return Err(bad(format!("{what} is {v}, not a number from 0 to 100")));
            }
        }
        for (from, row) in &rates.direction_confusion {
            for (to, &p) in row {
                share(
                    &format!("direction_confusion.{}.{}", from.label(), to.label()),
                    p,
                )?;
            }
            let sum: f64 = row.values().sum();
            if sum > 1.0 + 1e-6 {
                return Err(bad(format!(
                    "direction_confusion.{} sums to {sum:.3}, more than 1",
                    from.label()
                )));
            }
        }
        Ok(rates)
    }

    /// The calibrated Gemini-2.0-Flash model.
    pub fn gemini() -> Self {
        // The embedded file is tested; a broken one is a build defect, not user input.
        serde_json::from_str(GEMINI_MODEL_JSON)
            .unwrap_or_else(|e| panic!("embedded perception model: {e}"))
    }
}

impl Default for NoiseRates {
    fn default() -> Self {
        NoiseRates::gemini()
    }
}

/// A seeded error model of a real VLM parser.
pub struct NoisyPerception {
    pub rates: NoiseRates,
}

/// Names a parser invents most often: symbols common on real boards.
const HALLUCINATED_NAMES: [&str; 6] = [
    "TOILET",
    "EXIT",
    "PASSENGER LIFTS",
    "INFORMATION",
    "WHEELCHAIR ACCESSIBILITY",
    "STAIRS",
];

impl PerceptionModel for NoisyPerception {
    fn name(&self) -> &'static str {
        "noisy"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        let r = &self.rates;
        let angle = (view.view_angle_deg / 75.0).clamp(0.0, 2.0);
        let dist = (view.distance_m / 30.0).clamp(0.0, 2.0);
        let factor = (1.0 + r.oblique_gain * angle * angle) * (1.0 + r.distance_gain * dist * dist);
        let p = |base: f64| (base * factor).clamp(0.0, 0.95);
        let perfect = rng.random_bool((r.perfect_reading_rate / factor).clamp(0.0, 1.0));
        // What stands in front of an occluded board hides its lower lines: no reader,
        // however good, reads them (the rendered board is drawn the same way).
        let visible = &sign.cues[..visible_cue_count(sign.cues.len(), sign.occlusion)];
        let mut cues = Vec::new();
        for cue in visible.iter().filter(|_| perfect) {
            cues.push(cue.clone());
        }
        for cue in visible.iter().filter(|_| !perfect) {
            let k = if cue.label == Label::Text {
                &r.text
            } else {
                &r.symbol
            };
            if rng.random_bool(p(k.drop_rate)) {
                continue;
            }
            let mut cue = cue.clone();
            if rng.random_bool(p(k.wrong_direction_rate)) {
                let from = cue.dir.0[0];
                let to = match r
                    .direction_confusion
                    .get(&from)
                    .filter(|row| !row.is_empty())
                {
                    Some(row) => {
                        sample_row(row, rng).unwrap_or_else(|| confuse_direction(from, rng))
                    }
                    None => confuse_direction(from, rng),
                };
                cue.dir = Directions::one(to);
            }
            if rng.random_bool(p(k.name_corruption_rate)) {
                cue.place = corrupt_name(&cue.place, rng);
            }
            cues.push(cue);
        }
        for _ in 0..2 {
            if rng.random_bool(p(r.hallucination_rate)) {
                let name = HALLUCINATED_NAMES[rng.random_range(0..HALLUCINATED_NAMES.len())];
                let dir = PLANAR_DIRECTIONS[rng.random_range(0..PLANAR_DIRECTIONS.len())];
                cues.push(Cue {
                    place: name.to_string(),
                    label: Label::Symbol,
                    dir: Directions::one(dir),
                });
            }
        }
        Ok(SignReading {
            track_id: sign.id,
            cues,
            errors: Vec::new(),
        })
    }
}

/// How many of a board's `cue_count` lines, laid out top to bottom, stay readable when
/// the lower `occlusion` share of its height is hidden: a line is read while its middle
/// is in sight.
fn visible_cue_count(cue_count: usize, occlusion: f64) -> usize {
    let shown = 1.0 - occlusion.clamp(0.0, 0.9);
    ((cue_count as f64 * shown + 0.5).floor() as usize).min(cue_count)
}

/// Draws a direction from a confusion-matrix row.
fn sample_row(row: &BTreeMap<Direction, f64>, rng: &mut ChaCha8Rng) -> Option<Direction> {
    let total: f64 = row.values().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut x = rng.random::<f64>() * total;
    for (d, w) in row {
        if x < *w {
            return Some(*d);
        }
        x -= w;
    }
    row.keys().last().copied()
}

/// Wrong directions are mostly a neighbouring sector, sometimes left/right swapped, as
/// in the released VLM predictions.
fn confuse_direction(d: Direction, rng: &mut ChaCha8Rng) -> Direction {
    let Some(off) = d.navigation_offset_deg() else {
        return PLANAR_DIRECTIONS[rng.random_range(0..PLANAR_DIRECTIONS.len())];
    };
    let roll: f64 = rng.random();
    let new_off = if roll < 0.7 {
        off + if rng.random_bool(0.5) { 45.0 } else { -45.0 }
    } else if roll < 0.9 {
        -off
    } else {
        off + 180.0
    };
    let candidate = Direction::from_offset_deg(new_off);
    if candidate == d {
        Direction::from_offset_deg(off + 90.0)
    } else {
        candidate
    }
}

/// OCR-like damage: a character dropped or swapped, or the name truncated.
fn corrupt_name(name: &str, rng: &mut ChaCha8Rng) -> String {
    let chars: Vec<char> = name.chars().collect();
    if chars.len() < 3 {
        return format!("{name}?");
    }
    let i = rng.random_range(0..chars.len());
    match rng.random_range(0..3) {
        0 => chars
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, c)| *c)
            .collect(),
        1 => {
            let mut c = chars.clone();
            c[i] = if c[i] == 'O' {
                '0'
            } else if c[i] == 'I' {
                '1'
            } else {
                'X'
            };
            c.into_iter().collect()
        }
        _ => chars[..chars.len() * 2 / 3].iter().collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn board(n: usize) -> SignFeature {
        SignFeature {
            id: 1,
            x_m: 0.0,
            y_m: 0.0,
            level: 0,
            facing_deg: 0.0,
            cues: (0..n)
                .map(|i| Cue::text(&format!("PLACE NUMBER {i}"), Direction::Left))
                .collect(),
            size_m: [1.2, 0.6],
            height_m: 2.2,
            reading: None,
            source: None,
            occlusion: 0.0,
        }
    }

    fn fully_right_rate(view: ViewGeometry) -> f64 {
        let mut model = NoisyPerception {
            rates: NoiseRates::default(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let sign = board(6);
        let trials = 4000;
        let right = (0..trials)
            .filter(|_| {
                model
                    .read(&sign, view, &mut rng)
                    // As the paper scores signs: every printed cue read right, extras allowed.
                    .map(|r| sign.cues.iter().all(|c| r.cues.contains(c)))
                    .unwrap_or(false)
            })
            .count();
        right as f64 / trials as f64
    }

    #[test]
    fn head_on_reading_is_fully_right_about_as_often_as_the_best_vlm() {
        let rate = fully_right_rate(ViewGeometry {
            distance_m: 2.0,
            view_angle_deg: 0.0,
        });
        assert!(
            (0.38..=0.55).contains(&rate),
            "head-on fully-right rate {rate}"
        );
    }

    #[test]
    fn oblique_and_far_readings_are_worse() {
        let head_on = fully_right_rate(ViewGeometry {
            distance_m: 2.0,
            view_angle_deg: 0.0,
        });
        let oblique = fully_right_rate(ViewGeometry {
            distance_m: 2.0,
            view_angle_deg: 60.0,
        });
        let far = fully_right_rate(ViewGeometry {
            distance_m: 25.0,
            view_angle_deg: 0.0,
        });
        assert!(oblique < head_on * 0.6, "{oblique} vs {head_on}");
        assert!(far < head_on * 0.7, "{far} vs {head_on}");
    }

    #[test]
    fn an_occluded_board_never_gives_its_hidden_lines() {
        assert_eq!(visible_cue_count(6, 0.0), 6);
        assert_eq!(visible_cue_count(6, 0.5), 3);
        assert_eq!(visible_cue_count(4, 0.3), 3);
        assert_eq!(visible_cue_count(1, 0.4), 1);
        assert_eq!(visible_cue_count(1, 0.6), 0);
        assert_eq!(visible_cue_count(0, 0.5), 0);
        let mut model = NoisyPerception {
            rates: NoiseRates::default(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut sign = board(6);
        sign.occlusion = 0.5;
        let hidden: Vec<&str> = sign.cues[3..].iter().map(|c| c.place.as_str()).collect();
        let view = ViewGeometry {
            distance_m: 2.0,
            view_angle_deg: 0.0,
        };
        let mut upper_lines_read = 0;
        for _ in 0..500 {
            let reading = model.read(&sign, view, &mut rng).unwrap();
            assert!(
                reading
                    .cues
                    .iter()
                    .all(|c| !hidden.contains(&c.place.as_str())),
                "{:?}",
                reading.cues
            );
            upper_lines_read += reading.cues.len();
        }
        // The lines in sight are still read.
        assert!(upper_lines_read > 500, "{upper_lines_read}");
    }

    #[test]
    fn confusions_always_change_the_direction() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for d in PLANAR_DIRECTIONS {
            for _ in 0..50 {
                assert_ne!(confuse_direction(d, &mut rng), d);
            }
        }
    }
}
