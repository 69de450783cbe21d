//! Offline sign reading: the reader on generated varied signs (a seed range no tuning
//! looked at), its JSON through `eval recognition`, its shape rules on drawn arrows and
//! pictograms, and missions that read every sign with it and no network. The OCR models
//! come from `scripts/fetch_models.sh` (the test command runs it).

use proptest::prelude::*;
use signnav::board_drawing::render_board_styled;
use signnav::board_drawing::styles::{ArrowStyle, BoardFont, BoardLayout, BoardStyle, SCHEMES};
use signnav::cue::{Cue, Direction, Directions, Label};
use signnav::floorplan::SignFeature;
use signnav::perception::ocr::{OcrEngine, TextLine};
use signnav::perception::sign_reader::{read_layout, OfflineSignReader};
use signnav::sim::sign_set::generate_sign;
use std::path::{Path, PathBuf};
use std::process::Command;

fn models() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/models");
    assert!(
        dir.join(signnav::perception::ocr::DET_FILE).is_file(),
        "OCR models missing in {}: run `bash scripts/fetch_models.sh` (scripts/test.sh does)",
        dir.display()
    );
    dir
}

fn reader() -> OfflineSignReader {
    OfflineSignReader::new(OcrEngine::load(&models()).unwrap(), Vec::new())
}

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn squash(place: &str) -> String {
    place
        .to_uppercase()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect()
}

fn sorted_dirs(cue: &Cue) -> Vec<Direction> {
    let mut d: Vec<Direction> = cue.dir.iter().collect();
    d.sort();
    d
}

/// Reads `n` generated signs of `seed` (each crop shrunk to at most `long_side_px` on its
/// long side, when given): (signs read whole, places read right, directions right on
/// those places).
fn read_generated(seed: u64, n: usize, long_side_px: Option<u32>) -> (usize, usize, usize) {
    let mut reader = reader();
    let (mut whole, mut places_right, mut directions_right) = (0, 0, 0);
    for i in 0..n {
        let g = generate_sign(seed, i as u64);
        let crop = match long_side_px {
            Some(px) => {
                let k = f64::from(px) / f64::from(g.crop.width().max(g.crop.height()));
                let w = (f64::from(g.crop.width()) * k).round() as u32;
                let h = (f64::from(g.crop.height()) * k).round() as u32;
                image::imageops::resize(&g.crop, w, h, image::imageops::FilterType::Triangle)
            }
            None => g.crop.clone(),
        };
        let read = reader.read(&crop).unwrap();
        let mut all = true;
        for cue in &g.sign.cues {
            match read
                .cues
                .iter()
                .find(|r| squash(&r.cue.place) == squash(&cue.place))
            {
                Some(r) => {
                    places_right += 1;
                    if sorted_dirs(&r.cue) == sorted_dirs(cue) {
                        directions_right += 1;
                    } else {
                        all = false;
                    }
                }
                None => all = false,
            }
        }
        whole += usize::from(all);
    }
    (whole, places_right, directions_right)
}

#[test]
fn generated_signs_of_an_untuned_seed_are_mostly_read_whole() {
    // Seed 424242: the reader was tuned on seeds 7 and 8 only.
    let n = 40;
    let (whole, places_right, directions_right) = read_generated(424_242, n, None);
    // The targets are 60% of signs whole and 90% of directions on places read
    // right; this small sample has to come close (the benchmark measures 500).
    assert!(whole * 100 >= n * 55, "{whole}/{n} signs read whole");
    assert!(
        directions_right * 100 >= places_right * 88,
        "{directions_right}/{places_right} directions right"
    );
}

#[test]
fn boards_seen_small_from_afar_are_still_read() {
    // 250 px on the long side: what a 1280 px camera sees of a board from a reading
    // viewpoint 3 m away. Read as they came, such crops lost their arrows (35.6% of
    // signs whole and 57.7% of directions right at 200 px on the benchmark's 500); the
    // reader scales them up first (63.8% and 94.2%).
    let n = 30;
    let (whole, places_right, directions_right) = read_generated(515_151, n, Some(250));
    assert!(whole * 100 >= n * 50, "{whole}/{n} signs read whole");
    assert!(
        directions_right * 100 >= places_right * 85,
        "{directions_right}/{places_right} directions right"
    );
}

fn sign(cues: Vec<Cue>, size_m: [f64; 2]) -> SignFeature {
    SignFeature {
        id: 7,
        x_m: 0.0,
        y_m: 0.0,
        level: 0,
        facing_deg: 0.0,
        cues,
        size_m,
        height_m: 2.0,
        reading: None,
        source: None,
        occlusion: 0.0,
    }
}

#[test]
fn each_layout_pairs_arrows_with_their_lines() {
    let mut reader = reader();
    let cues = vec![
        Cue::text("RADIOLOGY", Direction::Left),
        Cue::text("PHARMACY", Direction::Left),
        Cue::text("MAIN ENTRANCE", Direction::Right),
        Cue {
            place: "TOILETS".into(),
            label: Label::Symbol,
            dir: Directions::one(Direction::Straight),
        },
    ];
    let board = sign(cues.clone(), [1.6, 0.9]);
    for layout in [
        BoardLayout::ArrowBeforeText,
        BoardLayout::ArrowAfterText,
        BoardLayout::ArrowHeadsGroup,
        BoardLayout::ArrowColumns,
        BoardLayout::SplitPanels,
    ] {
        let mut style = BoardStyle::classic();
        style.layout = layout;
        style.scheme = SCHEMES[2];
        let image = render_board_styled(&board, 640, &style);
        let read = reader.read(&image).unwrap();
        for cue in &cues {
            let got = read
                .cues
                .iter()
                .find(|r| squash(&r.cue.place) == squash(&cue.place))
                .unwrap_or_else(|| panic!("{layout:?}: {} not read: {:?}", cue.place, read.cues));
            assert_eq!(got.cue.dir, cue.dir, "{layout:?}: {}", cue.place);
            assert_eq!(got.cue.label, cue.label, "{layout:?}: {}", cue.place);
        }
    }
}

/// A split-panel board with one group of six (as the hospital's boards sent one way): the
/// one big arrow stands at the middle of a list taller than itself and governs it all.
#[test]
fn one_big_arrow_beside_a_tall_list_governs_every_line_of_it() {
    let mut reader = reader();
    let mut cues: Vec<Cue> = [
        "TOWER C",
        "COMMUNITY HOSPITAL",
        "TOWER B",
        "WARDS",
        "EMERGENCY",
    ]
    .into_iter()
    .map(|p| Cue::text(p, Direction::StraightRight))
    .collect();
    cues.push(Cue {
        place: "FIRST AID".into(),
        label: Label::Symbol,
        dir: Directions::one(Direction::StraightRight),
    });
    let board = sign(cues.clone(), [1.2, 0.9]);
    for scheme in [SCHEMES[0], SCHEMES[2], SCHEMES[4]] {
        let mut style = BoardStyle::classic();
        style.layout = BoardLayout::SplitPanels;
        style.scheme = scheme;
        let image = render_board_styled(&board, 640, &style);
        let read = reader.read(&image).unwrap();
        for cue in cues.iter().filter(|c| c.label == Label::Text) {
            let got = read
                .cues
                .iter()
                .find(|r| squash(&r.cue.place) == squash(&cue.place))
                .unwrap_or_else(|| {
                    panic!("{}: {} not read: {:?}", scheme.name, cue.place, read.cues)
                });
            assert_eq!(got.cue.dir, cue.dir, "{}: {}", scheme.name, cue.place);
        }
    }
}

#[test]
fn translations_are_no_places_and_a_header_is_where_the_sign_stands() {
    let mut reader = reader();
    let board = sign(
        vec![
            Cue::text("TOWER B", Direction::Locational),
            Cue::text("EMERGENCY", Direction::Right),
            Cue::text("PHARMACY", Direction::Left),
        ],
        [1.5, 0.8],
    );
    let mut style = BoardStyle::classic();
    style.bilingual = true;
    style.font = BoardFont::Sans;
    style.arrow = ArrowStyle::InDisc;
    let read = reader
        .read(&render_board_styled(&board, 640, &style))
        .unwrap();
    let places: Vec<(String, Vec<Direction>)> = read
        .cues
        .iter()
        .map(|c| (c.cue.place.clone(), c.cue.dir.iter().collect()))
        .collect();
    assert!(
        places.contains(&("TOWER B".into(), vec![Direction::Locational])),
        "{places:?}"
    );
    assert!(
        places.contains(&("EMERGENCY".into(), vec![Direction::Right])),
        "{places:?}"
    );
    assert!(
        places.contains(&("PHARMACY".into(), vec![Direction::Left])),
        "{places:?}"
    );
    // KECEMASAN and FARMASI are the same places in Malay.
    assert_eq!(read.cues.len(), 3, "{places:?}");
    assert!(read.translations.len() >= 2, "{:?}", read.translations);
}

#[test]
fn read_json_is_scored_by_eval_recognition() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set");
    let pred = dir.path().join("pred.json");
    let sheet = dir.path().join("sheet.png");
    let out = signnav(&[
        "-q",
        "signs",
        "generate",
        "--count",
        "6",
        "--seed",
        "31",
        "--out",
        set.to_str().unwrap(),
        "--sheet",
        sheet.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Six crops, four to a row, in 300 px cells.
    let picture = image::open(&sheet).unwrap();
    assert_eq!(picture.width(), 4 * 300 + 5 * 8);
    let crops = set.join("crops");
    let out = signnav(&[
        "read",
        crops.to_str().unwrap(),
        "--out",
        pred.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("read time median"));
    let readings: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&pred).unwrap()).unwrap();
    assert_eq!(readings.as_object().unwrap().len(), 6);
    let first = &readings["gen31-00000_0"][0];
    assert!(
        first["box_px"].is_array() && first["confidence"].is_number(),
        "{first}"
    );
    let gt = set.join("gt_annotation.json");
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--symbol-sim",
        "charset",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scores: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(scores.to_string().contains("precision"), "{scores}");
    let out = signnav(&[
        "signs",
        "report",
        set.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("| layout |"));
    // Bad input is a clear error, not a panic.
    let out = signnav(&["read", dir.path().join("nothing.png").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = signnav(&[
        "signs",
        "generate",
        "--count",
        "0",
        "--out",
        set.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn generated_sets_are_the_same_for_the_same_seed() {
    let a = generate_sign(99, 3);
    let b = generate_sign(99, 3);
    assert_eq!(a.crop.as_raw(), b.crop.as_raw());
    assert_eq!(a.sign.cues, b.sign.cues);
    assert_ne!(generate_sign(99, 4).crop.as_raw(), a.crop.as_raw());
}

#[test]
fn a_rendered_mission_reads_every_board_offline_and_arrives() {
    let report = tempfile::NamedTempFile::new().unwrap();
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        "maps/hospital.geojson",
        "--goal",
        "Tower B",
        "--perception",
        "rendered",
        "--parser",
        "offline",
        "--seed",
        "11",
        "--report",
        report.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.path()).unwrap()).unwrap();
    assert_eq!(r["success"], true, "{}", r["stop_reason"]);
    assert_eq!(r["perception"], "rendered+offline");
    assert!(r["signs_read"].as_u64().unwrap() >= 1);
}

#[test]
fn a_geometric_mission_with_the_offline_parser_arrives() {
    let report = tempfile::NamedTempFile::new().unwrap();
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        "maps/mall.geojson",
        "--goal",
        "Food Court",
        "--perception",
        "offline",
        "--seed",
        "5",
        "--report",
        report.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.path()).unwrap()).unwrap();
    assert_eq!(r["success"], true, "{}", r["stop_reason"]);
}

fn small_image() -> impl Strategy<Value = (u32, u32, Vec<u8>)> {
    (1u32..48, 1u32..48).prop_flat_map(|(w, h)| {
        (
            Just(w),
            Just(h),
            prop::collection::vec(any::<u8>(), (w * h * 3) as usize),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_layout_rules_never_panic_on_any_picture_and_lines(
        (w, h, pixels) in small_image(),
        lines in prop::collection::vec(
            ((-20.0f32..80.0, -20.0f32..80.0, 0.0f32..60.0, 0.0f32..30.0), ".{0,12}", 0.0f32..1.0),
            0..6,
        ),
    ) {
        let image = image::RgbImage::from_raw(w, h, pixels).unwrap();
        let lines: Vec<TextLine> = lines
            .into_iter()
            .map(|((x, y, bw, bh), text, confidence)| TextLine {
                quad_px: [[x, y], [x + bw, y], [x + bw, y + bh], [x, y + bh]],
                box_score: 1.0,
                text,
                confidence,
            })
            .collect();
        let out = read_layout(&image, &lines, &["TOWER B".to_string()]);
        prop_assert!(out.cues.iter().all(|c| !c.cue.dir.0.is_empty()));
    }
}
