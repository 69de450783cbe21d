//! The offline reader on real pixels: 116 crops a robot's detector cut from its own
//! camera stream in a university building (`fixtures/real_signs/`, MIT, see its
//! LICENSE.md), blurred, dim and seen at an angle, scored cue by cue with `eval cues`.
//! A development set (the reader was tuned against it): these floors catch a reader that
//! got worse on real signs; what it reads of signs nobody tuned for is measured elsewhere.

use signnav::room_range::{RoomNumber, RoomRange};
use std::path::Path;
use std::process::Command;

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(
            "SIGNNAV_MODELS",
            Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/models"),
        )
        .output()
        .unwrap()
}

fn read_real_set(pred: &Path) -> serde_json::Value {
    read_real_set_with(pred, &[])
}

/// `signnav read` over the real set with `extra` arguments, its JSON written to `pred`.
fn read_real_set_with(pred: &Path, extra: &[&str]) -> serde_json::Value {
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(".cache/models")
            .join(signnav::perception::ocr::DET_FILE)
            .is_file(),
        "OCR models missing: run `bash scripts/fetch_models.sh` (scripts/test.sh does)"
    );
    let mut args = vec![
        "read",
        "fixtures/real_signs/crops",
        "--out",
        pred.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = signnav(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(pred).unwrap()).unwrap()
}

/// `eval cues --json` of the readings in `pred` against the real set's ground truth.
fn cue_table(pred: &Path) -> serde_json::Value {
    let out = signnav(&[
        "eval",
        "cues",
        "--gt",
        "fixtures/real_signs/gt_annotation.json",
        "--pred",
        pred.to_str().unwrap(),
        "--images",
        "fixtures/real_signs/crops",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The share of the cues of crops 200 px and wider read right (text and direction).
fn wide_share(table: &serde_json::Value) -> f64 {
    let wide = &table["wide"];
    wide["text_and_direction_right"].as_f64().unwrap() / wide["cues"].as_f64().unwrap()
}

/// Of the cues on crops 200 px and wider, at least 72 % come out with the right text and
/// direction (76 % when this was written; 71 % before a tile's arrow was read by its
/// shaft, 47 % before arrows on tiles were read by the tile's own threshold and ranges
/// mended); the table names every width bin.
#[test]
fn real_crops_200_px_and_wider_are_mostly_read_right() {
    let dir = tempfile::tempdir().unwrap();
    let pred = dir.path().join("pred.json");
    read_real_set(&pred);
    let table = cue_table(&pred);
    assert_eq!(table["all"]["crops"], 116, "{table}");
    assert_eq!(table["all"]["cues"], 848, "{table}");
    assert!(
        table["missing_images"].as_array().unwrap().is_empty(),
        "{table}"
    );
    let share = wide_share(&table);
    assert!(
        share >= 0.72,
        "cues right on crops >= 200 px: {share:.3}\n{table}"
    );
}

/// The room-number ranges of the real signs come out whole and as ranges: a robot sent
/// to room 2-241 finds the cue that holds it ("2-224 to 2-260", straight on) on most
/// wide crops of the sign that prints it.
#[test]
fn real_range_cues_are_read_as_ranges_that_hold_their_rooms() {
    let dir = tempfile::tempdir().unwrap();
    let readings = read_real_set(&dir.path().join("pred.json"));
    let goal = RoomNumber::in_name("room 2-241").unwrap();
    let (mut wide_c_crops, mut found) = (0, 0);
    for (key, cues) in readings.as_object().unwrap() {
        let path = Path::new("fixtures/real_signs/crops").join(format!("{key}.jpg"));
        let (w, _) =
            image::image_dimensions(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        if !key.starts_with("umn_c_") || w < 200 {
            continue;
        }
        wide_c_crops += 1;
        let holds = cues.as_array().unwrap().iter().any(|c| {
            RoomRange::parse(c["place"].as_str().unwrap_or("")).is_some_and(|r| r.holds(&goal))
                && c["dir"] == "straight"
        });
        found += usize::from(holds);
    }
    assert!(wide_c_crops >= 20, "{wide_c_crops}");
    assert!(
        found * 2 >= wide_c_crops,
        "the range holding 2-241 read straight on {found} of {wide_c_crops} wide crops"
    );
}

/// A robot sees a board in several frames as it drives up to it: each crop read fused
/// with up to four crops before it of the same board gets at least 85 % of the cues of
/// crops 200 px and wider right (95 % when this was written, against 71 % one view at a
/// time).
#[test]
fn views_of_one_board_fused_read_real_crops_better_than_one_view() {
    let dir = tempfile::tempdir().unwrap();
    let pred = dir.path().join("fused.json");
    read_real_set_with(&pred, &["--fuse-views", "5"]);
    let table = cue_table(&pred);
    let share = wide_share(&table);
    assert!(
        share >= 0.85,
        "fused cues right on crops >= 200 px: {share:.3}\n{table}"
    );
}

/// The trigger on real crops, knowing the places of a building that has these signs (the
/// places they name, four rooms their ranges hold) and of another (the campus map's, as
/// distractors): every place it says it saw is on the sign in front of it (precision at
/// least 0.95; 199 of 199 when this was written), and it fires on most wide crops.
#[test]
fn the_trigger_on_real_crops_names_only_places_on_the_sign() {
    use signnav::perception::ocr::OcrEngine;
    use signnav::perception::trigger::SignTrigger;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gt: serde_json::Value = serde_json::from_slice(
        &std::fs::read(root.join("fixtures/real_signs/gt_annotation.json")).unwrap(),
    )
    .unwrap();
    let campus =
        signnav::floorplan::load_floor_plan_file(&root.join("maps/campus.geojson")).unwrap();
    let mut places: Vec<String> = campus.places.iter().map(|p| p.name.clone()).collect();
    for name in [
        "Amundson Hall",
        "Classroom 2-260",
        "Main Elevators",
        "Restrooms",
        "Stairs",
        "Vending Services",
        "Room 2-241",
        "Room 2-105",
        "Room 2-210",
        "Room 2-272",
    ] {
        places.push(name.to_string());
    }
    let ocr =
        OcrEngine::load(&root.join(".cache/models")).expect("run `bash scripts/fetch_models.sh`");
    let mut trigger = SignTrigger::new(ocr, places);
    let key = signnav::cue::normalize_place_name;
    let (mut named, mut on_sign, mut wide_crops, mut wide_fired) = (0, 0, 0, 0);
    let mut wrong = Vec::new();
    for sign in gt.as_array().unwrap() {
        let stem = sign["imagePath"].as_str().unwrap().trim_end_matches(".jpg");
        let path = root.join(format!("fixtures/real_signs/crops/{stem}_0.jpg"));
        let image = image::open(&path).unwrap().to_rgb8();
        trigger.reset();
        let decision = trigger.decide(&image).unwrap();
        if image.width() >= 200 {
            wide_crops += 1;
            wide_fired += usize::from(decision.fire);
        }
        let labels: Vec<String> = sign["annotation"][0]["text labels"]
            .as_object()
            .unwrap()
            .keys()
            .map(|k| key(k))
            .collect();
        for seen in &decision.places_seen {
            named += 1;
            if labels.contains(&key(&seen.place)) {
                on_sign += 1;
            } else {
                wrong.push(format!("{stem}: {} (read {:?})", seen.place, seen.text));
            }
        }
    }
    assert!(named >= 100, "{named} places named");
    let precision = on_sign as f64 / named as f64;
    assert!(precision >= 0.95, "precision {precision:.3}: {wrong:?}");
    assert!(
        wide_fired * 10 >= wide_crops * 9,
        "fired on {wide_fired} of {wide_crops} wide crops"
    );
}

/// The parser a robot's missions use (`offline`, as `ros mission` runs it) fuses the
/// views of a tracked board: each wide crop read as the viewpoint's crop of a board whose
/// previous wide crop was its best view on the way there (`add_view`) gets more cues
/// right than the same crop read alone (two views 87 % of the cues when this was
/// written, one 76 %), and the views of one board are kept together.
#[test]
fn a_tracked_board_is_read_fused_with_its_view_on_the_way() {
    use signnav::sim::offline_perception::OfflinePerception;
    use signnav::sim::perception::PerceptionModel;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gt: serde_json::Value = serde_json::from_slice(
        &std::fs::read(root.join("fixtures/real_signs/gt_annotation.json")).unwrap(),
    )
    .unwrap();
    let mut crops: Vec<(String, image::RgbImage, serde_json::Value)> = Vec::new();
    for sign in gt.as_array().unwrap() {
        let stem = sign["imagePath"].as_str().unwrap().trim_end_matches(".jpg");
        let path = root.join(format!("fixtures/real_signs/crops/{stem}_0.jpg"));
        let image = image::open(&path).unwrap().to_rgb8();
        if image.width() >= 200 {
            crops.push((
                stem.to_string(),
                image,
                sign["annotation"][0]["text labels"].clone(),
            ));
        }
    }
    crops.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(crops.len() >= 60, "{} wide crops", crops.len());
    let key = signnav::cue::normalize_place_name;
    let right = |reading: &signnav::world::SignReading, labels: &serde_json::Value| {
        labels
            .as_object()
            .unwrap()
            .iter()
            .filter(|(place, dir)| {
                reading.cues.iter().any(|c| {
                    key(&c.place) == key(place) && serde_json::to_value(&c.dir).unwrap() == **dir
                })
            })
            .count()
    };
    let mut alone = OfflinePerception::load(Vec::new()).expect("OCR models");
    let mut fused = OfflinePerception::load(Vec::new()).expect("OCR models");
    let (mut cues, mut right_alone, mut right_fused) = (0, 0, 0);
    for (k, pair) in crops.windows(2).enumerate() {
        let [(before, view, _), (stem, crop, labels)] = pair else {
            unreachable!()
        };
        // Two crops of one board (the same sign letter), one track per pair.
        if before[..5] != stem[..5] {
            continue;
        }
        let track = k as i64;
        cues += labels.as_object().unwrap().len();
        if let Ok(r) = alone.read_unmapped_crop(1_000_000 + track, crop) {
            right_alone += right(&r, labels);
        }
        fused.add_view(track, view);
        if let Ok(r) = fused.read_unmapped_crop(track, crop) {
            right_fused += right(&r, labels);
        }
        assert_eq!(fused.views_of(track), 2, "{stem}");
    }
    eprintln!("views fused: {right_fused} of {cues} cues right, alone {right_alone}");
    assert!(cues >= 300, "{cues} cues");
    assert!(
        right_fused > right_alone && right_fused * 100 >= cues * 80,
        "fused {right_fused}, alone {right_alone} of {cues} cues"
    );
}
