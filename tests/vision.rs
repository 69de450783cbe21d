//! The vision pipeline on rendered pictures with the real PP-OCRv6 tiny models (fetched by
//! `scripts/fetch_models.sh`, which the test command runs).

use image::{Rgb, RgbImage};
use signnav::camera::CameraIntrinsics;
use signnav::cue::{Cue, Direction};
use signnav::floorplan::{FloorPlan, SignFeature};
use signnav::perception::ocr::OcrEngine;
use signnav::perception::trigger::SignTrigger;
use signnav::sim::board::{render_board, PANEL_RGB};
use signnav::sim::camera_render::{CameraPose, SceneRenderer};
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/models");
    assert!(
        dir.join(signnav::perception::ocr::DET_FILE).is_file(),
        "OCR models missing in {}: run `bash scripts/fetch_models.sh` (scripts/test.sh does)",
        dir.display()
    );
    dir
}

fn board(places: &[&str], size_m: [f64; 2]) -> SignFeature {
    let dirs = [
        Direction::Left,
        Direction::Right,
        Direction::Straight,
        Direction::BackLeft,
    ];
    SignFeature {
        id: 1,
        x_m: 0.0,
        y_m: 0.0,
        level: 0,
        facing_deg: 0.0,
        cues: places
            .iter()
            .enumerate()
            .map(|(i, p)| Cue::text(p, dirs[i % dirs.len()]))
            .collect(),
        size_m,
        height_m: 2.0,
        reading: None,
        source: None,
    }
}

/// The board on a grey wall with a margin, as a camera would frame it.
fn on_wall(board: &RgbImage, margin: u32) -> RgbImage {
    let mut out = RgbImage::from_pixel(
        board.width() + 2 * margin,
        board.height() + 2 * margin,
        Rgb([190, 186, 176]),
    );
    image::imageops::overlay(&mut out, board, margin as i64, margin as i64);
    out
}

fn texts(ocr: &mut OcrEngine, image: &RgbImage) -> Vec<String> {
    ocr.read(image)
        .unwrap()
        .into_iter()
        .filter(|l| l.confidence >= 0.8)
        // An arrow glyph beside a name is read as an arrow character: keep the name.
        .map(|l| signnav::perception::ocr::split_arrows(&l.text).1)
        .filter(|t| !t.is_empty())
        .collect()
}

#[test]
fn ocr_reads_rendered_boards_exactly_across_sizes_rotations_blur_and_noise() {
    let mut ocr = OcrEngine::load(&models()).unwrap();
    let places = ["TOWER B", "RADIOLOGY", "CAFE 24", "LIFTS"];
    let sign = board(&places, [1.2, 0.9]);
    let mut failures = Vec::new();
    let mut cases = 0;
    for width in [360u32, 640, 1200] {
        let base = on_wall(&render_board(&sign, width), width / 10);
        let variants: Vec<(String, RgbImage)> = vec![
            ("plain".into(), base.clone()),
            ("rotated +4".into(), rotate(&base, 4.0)),
            ("rotated -4".into(), rotate(&base, -4.0)),
            ("blurred".into(), image::imageops::blur(&base, 1.2)),
            (
                "noisy".into(),
                imageproc::noise::gaussian_noise(&base, 0.0, 10.0, 7),
            ),
        ];
        for (what, image) in variants {
            cases += 1;
            let read = texts(&mut ocr, &image);
            for place in places {
                if !read.iter().any(|t| t == place) {
                    failures.push(format!(
                        "{width}px {what}: {place:?} not read exactly (read {read:?})"
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases,
        failures.join("\n")
    );
}

fn rotate(image: &RgbImage, degrees: f32) -> RgbImage {
    imageproc::geometric_transformations::rotate_about_center(
        image,
        degrees.to_radians(),
        imageproc::geometric_transformations::Interpolation::Bilinear,
        Rgb([190, 186, 176]),
    )
}

#[test]
fn a_long_thin_overhead_board_reads_whole() {
    let mut ocr = OcrEngine::load(&models()).unwrap();
    let sign = board(&["EMERGENCY DEPARTMENT AND RADIOLOGY"], [19.0, 2.3]);
    let image = render_board(&sign, 1900);
    assert_eq!((image.width(), image.height()), (1900, 230));
    let read = texts(&mut ocr, &image);
    assert!(
        read.iter()
            .any(|t| t == "EMERGENCY DEPARTMENT AND RADIOLOGY"),
        "{read:?}"
    );
}

fn hospital() -> FloorPlan {
    FloorPlan::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/hospital.geojson")).unwrap()
}

#[test]
fn the_trigger_rejects_bare_walls_and_fires_on_boards_naming_known_places() {
    let plan = hospital();
    let places: Vec<String> = plan.places.iter().map(|p| p.name.clone()).collect();
    let mut trigger = SignTrigger::new(OcrEngine::load(&models()).unwrap(), places);
    let k = CameraIntrinsics::default();
    let mut renderer = SceneRenderer::new();
    let sign = &plan.signs[0];
    let f = sign.facing_deg.to_radians();
    // 2.5 m in front of the board, facing it; then the same spot facing away.
    let facing = CameraPose {
        x_m: sign.x_m + 2.5 * f.cos(),
        y_m: sign.y_m + 2.5 * f.sin(),
        level: sign.level,
        heading_rad: f + std::f64::consts::PI,
        height_m: 1.2,
    };
    let frame = renderer.render(&plan, &k, &facing, &[]);
    let decision = trigger.decide(&frame.rgb).unwrap();
    assert!(decision.fire, "{}", decision.reason);
    let seen: Vec<&str> = decision
        .places_seen
        .iter()
        .map(|p| p.place.as_str())
        .collect();
    assert!(seen.contains(&"Tower B"), "{seen:?} / {:?}", decision.lines);
    let away = CameraPose {
        heading_rad: f,
        ..facing
    };
    trigger.reset();
    let frame = renderer.render(&plan, &k, &away, &[]);
    let decision = trigger.decide(&frame.rgb).unwrap();
    assert!(!decision.fire, "{} {:?}", decision.reason, decision.lines);
    assert_eq!(decision.legible_chars, 0);
    // A blank panel (a board with no text) does not fire either.
    let blank = RgbImage::from_pixel(640, 480, PANEL_RGB);
    assert!(!trigger.decide(&blank).unwrap().fire);
}
