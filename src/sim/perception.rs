//! Perception models of the simulator: how a parser reads a sign from a viewpoint.
//!
//! Long because every simulated parser (oracle, recorded, noisy, offline, vlm) implements
//! the one trait here, with its tests; each is short.

use crate::cue::{Cue, Direction, Directions, Label, PLANAR_DIRECTIONS};
use crate::floorplan::SignFeature;
use crate::world::SignReading;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How the camera sits relative to a sign when it is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewGeometry {
    pub distance_m: f64,
    /// Angle between the board's normal and the direction to the camera.
    pub view_angle_deg: f64,
}

/// Why a parser gave no reading. The world answers the core with its message (a
/// `SignRead` whose result is the text, as recordings keep it).
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("sign {sign_id} has no recorded reading")]
    NoRecordedReading { sign_id: i64 },
    #[error(
        "board {track_id} matches no sign of the floor plan, and the {parser} parser reads only \
         floor-plan signs (use a VLM)"
    )]
    NotAPlanSign { track_id: i64, parser: &'static str },
    #[cfg(feature = "vlm")]
    #[error("VLM: {0}")]
    Vlm(#[from] crate::perception::vlm::VlmError),
    #[error("VLM: no place agreed on by half the answers ({})", errors.join("; "))]
    NoAgreement { errors: Vec<String> },
    #[cfg(feature = "onnx")]
    #[error("offline reader: {0}")]
    Offline(#[from] crate::onnx_runtime::OnnxError),
    #[error("offline reader: no cue read")]
    NothingRead,
    /// The world could not give the parser a crop (no such board, not in view, cut by the
    /// frame's edge).
    #[error("{0}")]
    NoCrop(String),
}

impl ReadError {
    /// Whether the reader's endpoint is down (no connection, timeouts, 5xx, the circuit
    /// breaker open) rather than the board unreadable: the core waits such an outage out
    /// instead of giving the board up (`WorldResponse::Unavailable`).
    pub fn is_outage(&self) -> bool {
        match self {
            #[cfg(feature = "vlm")]
            ReadError::Vlm(e) => {
                e.is_endpoint_failure()
                    || matches!(e, crate::perception::vlm::VlmError::CircuitOpen { .. })
            }
            _ => false,
        }
    }
}

/// What a world answers the core for one read: the reading, a failed read (its reason, as
/// recordings keep it) or, while the reader's endpoint is down, `Unavailable`.
pub fn reading_response(result: Result<SignReading, ReadError>) -> crate::world::WorldResponse {
    use crate::world::WorldResponse;
    match result {
        Err(e) if e.is_outage() => WorldResponse::Unavailable {
            reason: e.to_string(),
        },
        result => WorldResponse::Reading {
            result: result.map_err(|e| e.to_string()),
        },
    }
}

/// Why a perception model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[cfg(feature = "onnx")]
    #[error("the offline parser needs the OCR models: {0}")]
    OcrModels(#[source] crate::onnx_runtime::OnnxError),
    #[error(
        "vlm perception needs a VLM endpoint: build it with VlmPerception (the CLI does so from \
         --endpoint/--vlm-config)"
    )]
    NeedsEndpoint,
    #[error("rendered is a camera, not a parser: its crops are read by --parser")]
    CameraNotParser,
    #[error(
        "{kind} perception needs the `{feature}` feature, which this signnav was built \
         without (build it with `--features {feature}`; it is on by default)"
    )]
    NotBuilt {
        kind: &'static str,
        feature: &'static str,
    },
    #[error("unknown perception {name:?} (expected one of {})", PerceptionKind::ALL.map(PerceptionKind::name).join(", "))]
    UnknownKind { name: String },
    #[error("perception model {name}: {message} (write one with `signnav eval calibrate --out`)")]
    BadModel { name: String, message: String },
}

/// A sign reader. Implementations must be deterministic given the RNG.
pub trait PerceptionModel: Send {
    fn name(&self) -> &'static str;
    fn read(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError>;

    /// Reads the sign from a camera crop (`rendered` camera). Models that do not look at
    /// pixels read the sign as [`PerceptionModel::read`] does.
    fn read_crop(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        _crop: &image::RgbImage,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        self.read(sign, view, rng)
    }

    /// The places of the building, for readers that snap what they read to known names
    /// (the VLM gets them in its prompt). Others ignore them.
    fn know_places(&mut self, _places: &[String]) {}

    /// Another crop of tracked board `track_id` (a view of it on the way to its
    /// viewpoint), for the next [`PerceptionModel::read_unmapped_crop`] of it to fuse
    /// with. Models that read one crop at a time ignore it.
    fn add_view(&mut self, _track_id: i64, _crop: &image::RgbImage) {}

    /// Reads a board that is on no floor plan (a robot's tracker found it) from its crop.
    /// Only models that look at pixels can; the others say so.
    fn read_unmapped_crop(
        &mut self,
        track_id: i64,
        _crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        Err(ReadError::NotAPlanSign {
            track_id,
            parser: self.name(),
        })
    }
}

/// Reads exactly the cues printed on the sign.
pub struct OraclePerception;

impl PerceptionModel for OraclePerception {
    fn name(&self) -> &'static str {
        "oracle"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        Ok(SignReading {
            track_id: sign.id,
            cues: sign.cues.clone(),
            errors: Vec::new(),
        })
    }
}

/// Returns the sign's recorded `reading` (what a real parser read), and fails on signs
/// without one, as a parser that returned nothing would.
pub struct RecordedPerception;

impl PerceptionModel for RecordedPerception {
    fn name(&self) -> &'static str {
        "recorded"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        match &sign.reading {
            Some(cues) => Ok(SignReading {
                track_id: sign.id,
                cues: cues.clone(),
                errors: Vec::new(),
            }),
            None => Err(ReadError::NoRecordedReading { sign_id: sign.id }),
        }
    }
}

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

/// Sign parsing by a vision-language model: the board is drawn as the camera crop
/// ([`crate::board_drawing`]) and sent with the structured prompt; the voted answer is the
/// reading. A failed or unreadable parse is an error on the read, and the mission goes on.
#[cfg(feature = "vlm")]
pub struct VlmPerception {
    pub reader: crate::perception::vlm::VlmReader,
    /// The filled prompt (known places of the floor plan included).
    pub prompt: String,
    pub crop_width_px: u32,
}

#[cfg(feature = "vlm")]
impl PerceptionModel for VlmPerception {
    fn name(&self) -> &'static str {
        "vlm"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        let crop = crate::board_drawing::render_board(sign, self.crop_width_px);
        self.parse_image(sign, &crop)
    }

    /// A camera crop goes as pixels only: no floor-plan key, so a replay server has to
    /// answer from what the image shows.
    fn read_crop(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        crop: &image::RgbImage,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        self.parse_png(sign.id, &crate::board_drawing::png_bytes(crop), None)
    }

    fn read_unmapped_crop(
        &mut self,
        track_id: i64,
        crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        self.parse_png(track_id, &crate::board_drawing::png_bytes(crop), None)
    }
}

#[cfg(feature = "vlm")]
impl VlmPerception {
    fn parse_image(
        &mut self,
        sign: &SignFeature,
        crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        let png = crate::board_drawing::png_bytes(crop);
        self.parse_png(sign.id, &png, Some(&sign.replay_key()))
    }

    fn parse_png(
        &mut self,
        track_id: i64,
        png: &[u8],
        key: Option<&str>,
    ) -> Result<SignReading, ReadError> {
        let voted = self
            .reader
            .read(&self.prompt, png, "image/png", key)
            .map_err(ReadError::Vlm)?;
        if voted.cues.is_empty() {
            return Err(ReadError::NoAgreement {
                errors: voted.errors,
            });
        }
        Ok(SignReading {
            track_id,
            cues: voted.cues.into_iter().map(|v| v.cue).collect(),
            errors: voted.errors,
        })
    }
}

/// The perception models by the names the command line, reports and recordings use
/// (`noisy-uncalibrated` for `NoisyUncalibrated`). `Rendered` is a camera, not a parser:
/// frames are rendered and the real chain runs on them, the crops read by another kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum PerceptionKind {
    /// Reads exactly the cues printed on the sign.
    Oracle,
    /// The sign's recorded reading (what a real parser read); fails on signs without one.
    Recorded,
    /// Errors drawn at the rates calibrated from Gemini-2.0-Flash's released answers.
    Noisy,
    /// Errors drawn at hand-set rates (for comparison with the calibrated ones).
    NoisyUncalibrated,
    /// The offline sign reader on the board as the camera would crop it (no network).
    Offline,
    /// A VLM endpoint (`--endpoint` or `--vlm-config`).
    Vlm,
    /// Rendered camera frames through the real chain; the crops read by `--parser`.
    Rendered,
}

impl PerceptionKind {
    pub const ALL: [PerceptionKind; 7] = [
        PerceptionKind::Oracle,
        PerceptionKind::Recorded,
        PerceptionKind::Noisy,
        PerceptionKind::NoisyUncalibrated,
        PerceptionKind::Offline,
        PerceptionKind::Vlm,
        PerceptionKind::Rendered,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PerceptionKind::Oracle => "oracle",
            PerceptionKind::Recorded => "recorded",
            PerceptionKind::Noisy => "noisy",
            PerceptionKind::NoisyUncalibrated => "noisy-uncalibrated",
            PerceptionKind::Offline => "offline",
            PerceptionKind::Vlm => "vlm",
            PerceptionKind::Rendered => "rendered",
        }
    }

    pub fn from_name(name: &str) -> Option<PerceptionKind> {
        PerceptionKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the kind reads a crop's pixels (and so runs on a robot's camera).
    pub fn reads_pixels(self) -> bool {
        matches!(self, PerceptionKind::Offline | PerceptionKind::Vlm)
    }
}

impl std::fmt::Display for PerceptionKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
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
