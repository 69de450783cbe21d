//! A generated sign set for benchmarking sign readers: seeded signs (places of hospitals,
//! campuses and malls, arrows in the directions real signs use, symbols), each drawn in a
//! seeded [`BoardStyle`] and put through seeded [`CropEffects`], with the ground truth in
//! the paper's annotation format so that `signnav eval recognition` scores any reader on
//! it. Sign `i` of seed `s` is the same on every machine.

use crate::board_drawing::effects::CropEffects;
use crate::board_drawing::{render_board_styled, BoardStyle, Pictogram};
use crate::cue::{Cue, Direction, Directions, Label};
use crate::floorplan::SignFeature;
use image::RgbImage;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

/// The most signs one set holds.
pub const MAX_SIGNS: u64 = 100_000;

/// Place names as hospital, campus and mall boards print them, including the near-twins
/// that trip readers ("TOWER A"/"TOWER B", "EXIT 1"/"EXIT 11").
const PLACES: [&str; 64] = [
    "TOWER A",
    "TOWER B",
    "TOWER C",
    "EXIT 1",
    "EXIT 11",
    "MAIN ENTRANCE",
    "EMERGENCY",
    "PHARMACY",
    "RADIOLOGY",
    "KIDNEY UNIT",
    "WARDS 41-48",
    "WARD 54",
    "CLINIC B2",
    "SPECIALIST CLINICS",
    "DAY SURGERY",
    "BLOOD BANK",
    "LABORATORY",
    "OUTPATIENT",
    "CASHIER",
    "ADMISSIONS",
    "VISITOR LIFT LOBBY A",
    "LIFT LOBBY B",
    "CAR PARK",
    "BUS STOP",
    "TAXI STAND",
    "FOOD COURT",
    "CAFETERIA",
    "LIBRARY",
    "LECTURE THEATRE 3",
    "SEMINAR ROOM 2",
    "STUDENT CENTRE",
    "SPORTS HALL",
    "ADMIN OFFICE",
    "REGISTRY",
    "BLOCK E4",
    "BLOCK S16",
    "ENGINEERING",
    "SCIENCE",
    "MEDICINE",
    "ARTS",
    "CONCOURSE",
    "ATRIUM",
    "NORTH WING",
    "SOUTH WING",
    "EAST CAR PARK",
    "LEVEL 3",
    "BASEMENT 2",
    "SUPERMARKET",
    "CINEMA",
    "CUSTOMER SERVICE",
    "KIDS ZONE",
    "PRAYER ROOM",
    "NURSING ROOM",
    "POST OFFICE",
    "BANK",
    "MRT STATION",
    "LINK BRIDGE",
    "GARDEN",
    "AUDITORIUM",
    "CHAPEL",
    "MORTUARY",
    "PHYSIOTHERAPY",
    "DENTAL CENTRE",
    "EYE CENTRE",
];

/// One generated sign: what is printed, how it is drawn, and the crop a reader gets.
pub struct GeneratedSign {
    /// The crop's key (`gen<seed>-<index>_0`): the image stem the ground truth names,
    /// annotation 0.
    pub key: String,
    pub sign: SignFeature,
    pub style: BoardStyle,
    pub effects: CropEffects,
    pub crop: RgbImage,
}

/// Directions as often as real boards show them (the paper's annotations: mostly
/// straight, left and right), plus the backward ones.
fn direction(rng: &mut ChaCha8Rng) -> Vec<Direction> {
    use Direction::*;
    let r: f64 = rng.random();
    let one = |d| vec![d];
    match r {
        r if r < 0.27 => one(Straight),
        r if r < 0.49 => one(Left),
        r if r < 0.71 => one(Right),
        r if r < 0.78 => one(StraightLeft),
        r if r < 0.85 => one(StraightRight),
        r if r < 0.90 => one(Back),
        r if r < 0.92 => one(BackLeft),
        r if r < 0.94 => one(BackRight),
        r if r < 0.97 => vec![Left, Right],
        _ => vec![StraightLeft, StraightRight],
    }
}

/// Sign `index` of set `seed`.
pub fn generate_sign(seed: u64, index: u64) -> GeneratedSign {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ index);
    let style = BoardStyle::seeded(rng.random());
    let n_cues = [1usize, 2, 2, 3, 3, 3, 4, 4, 5, 6][rng.random_range(0..10)];
    let mut names: Vec<&str> = PLACES.to_vec();
    names.shuffle(&mut rng);
    let mut cues = Vec::new();
    let mut symbols_used = Vec::new();
    // At most one place the sign stands at, as a header.
    if rng.random_bool(0.12) {
        if let Some(name) = names.pop() {
            cues.push(Cue {
                place: name.to_string(),
                label: Label::Text,
                dir: Directions::one(Direction::Locational),
            });
        }
    }
    while cues.len() < n_cues {
        let dir = Directions(direction(&mut rng));
        if rng.random_bool(0.2) {
            // Every class the renderer draws but the generic person.
            let symbols: Vec<Pictogram> = Pictogram::ALL
                .into_iter()
                .filter(|p| *p != Pictogram::Person)
                .collect();
            let p = symbols[rng.random_range(0..symbols.len())];
            if symbols_used.contains(&p) {
                continue;
            }
            symbols_used.push(p);
            cues.push(Cue {
                place: p.class_name().to_string(),
                label: Label::Symbol,
                dir,
            });
        } else if let Some(name) = names.pop() {
            cues.push(Cue {
                place: name.to_string(),
                label: Label::Text,
                dir,
            });
        } else {
            break;
        }
    }
    let width_m = rng.random_range(1.0..2.0);
    let sign = SignFeature {
        id: index as i64,
        x_m: 0.0,
        y_m: 0.0,
        level: 0,
        facing_deg: 0.0,
        cues,
        size_m: [width_m, width_m * rng.random_range(0.3..0.7)],
        height_m: 2.2,
        reading: None,
        source: None,
        occlusion: 0.0,
    };
    let board = render_board_styled(&sign, rng.random_range(520..640), &style);
    let effects = CropEffects::seeded(&mut rng);
    let mut crop = effects.apply(&board, &mut rng);
    // Crops reach readers at most 640 px wide (what the speed target is quoted for).
    if crop.width() > 640 {
        let h = (crop.height() as f64 * 640.0 / crop.width() as f64)
            .round()
            .max(1.0) as u32;
        crop = image::imageops::resize(&crop, 640, h, image::imageops::FilterType::Triangle);
    }
    GeneratedSign {
        key: format!("gen{seed}-{index:05}_0"),
        sign,
        style,
        effects,
        crop,
    }
}

/// The ground truth of `signs` in the paper's annotation format: one image per sign
/// (`<stem>.png`), its one annotation holding the text and symbol cues.
pub fn ground_truth_json(signs: &[GeneratedSign]) -> Value {
    let images: Vec<Value> = signs
        .iter()
        .map(|g| {
            let stem = g.key.strip_suffix("_0").unwrap_or(&g.key);
            let labels = |label: Label| -> Value {
                let mut m = serde_json::Map::new();
                for c in g.sign.cues.iter().filter(|c| c.label == label) {
                    let dirs: Vec<&str> = c.dir.iter().map(|d| d.label()).collect();
                    let v = if dirs.len() == 1 {
                        json!(dirs[0])
                    } else {
                        json!(dirs)
                    };
                    m.insert(c.place.clone(), v);
                }
                Value::Object(m)
            };
            json!({
                "imagePath": format!("{stem}.png"),
                "annotation": [{
                    "objectID": 0,
                    "boundingBox": [0, 0, g.crop.width(), g.crop.height()],
                    "text labels": labels(Label::Text),
                    "symbol labels": labels(Label::Symbol),
                    "mixed": {},
                }],
            })
        })
        .collect();
    Value::Array(images)
}

/// One line describing how a sign was drawn (for per-style breakdowns).
pub fn style_record(g: &GeneratedSign) -> Value {
    json!({
        "key": g.key,
        "layout": g.style.layout,
        "scheme": g.style.scheme.name,
        "font": g.style.font,
        "arrow": g.style.arrow,
        "bilingual": g.style.bilingual,
        "u_turn_for_back": g.style.u_turn_for_back,
        "yaw_deg": g.effects.yaw_deg,
        "blur_sigma_px": g.effects.blur_sigma_px,
        "glare": g.effects.glare.is_some(),
        "side_occlusion": g.effects.side_occlusion,
        "cues": g.sign.cues,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A style record names styles as a user reads them ("arrow-before-text", an arrow
    /// as {"kind": "solid", "shaft": 0.18, ...}), never in Rust's debug text.
    #[test]
    fn style_records_name_styles_plainly() {
        let mut kinds = std::collections::BTreeSet::new();
        for i in 0..40 {
            let record = style_record(&generate_sign(2027, i));
            for key in ["layout", "font"] {
                let name = record[key].as_str().unwrap();
                assert!(
                    name.chars().all(|c| c.is_ascii_lowercase() || c == '-'),
                    "{key}: {name:?}"
                );
            }
            let arrow = &record["arrow"];
            let kind = arrow["kind"].as_str().unwrap();
            kinds.insert(kind.to_string());
            if kind == "solid" {
                let shaft = arrow["shaft"].as_f64().unwrap();
                assert_eq!(shaft, (shaft * 1000.0).round() / 1000.0, "{arrow}");
            }
            assert!(!record.to_string().contains(" { "), "{record}");
        }
        assert!(kinds.len() >= 3, "{kinds:?}");
    }
}
