//! The vision pipeline on rendered pictures with the real PP-OCRv6 tiny models (fetched by
//! `scripts/fetch_models.sh`, which the test command runs).

use image::{Rgb, RgbImage};
use signnav::board_drawing::{render_board, PANEL_RGB};
use signnav::camera::CameraIntrinsics;
use signnav::cue::{Cue, Direction};
use signnav::floorplan::{FloorPlan, SignFeature};
use signnav::perception::ocr::OcrEngine;
use signnav::perception::trigger::SignTrigger;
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
        occlusion: 0.0,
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

/// A camera `standoff_m` in front of the plan's first board, facing it, 1.2 m up.
fn facing_first_sign(plan: &FloorPlan, standoff_m: f64) -> CameraPose {
    let sign = &plan.signs[0];
    let f = sign.facing_deg.to_radians();
    CameraPose {
        x_m: sign.x_m + standoff_m * f.cos(),
        y_m: sign.y_m + standoff_m * f.sin(),
        level: sign.level,
        heading_rad: f + std::f64::consts::PI,
        height_m: 1.2,
    }
}

#[test]
fn the_trigger_rejects_bare_walls_and_fires_on_boards_naming_known_places() {
    let plan = hospital();
    let places: Vec<String> = plan.places.iter().map(|p| p.name.clone()).collect();
    let mut trigger = SignTrigger::new(OcrEngine::load(&models()).unwrap(), places);
    let k = CameraIntrinsics::default();
    // The classic boards: this checks the trigger's rules, not its reach on every style.
    let mut renderer = SceneRenderer::classic();
    let f = plan.signs[0].facing_deg.to_radians();
    // 2.5 m in front of the board, facing it; then the same spot facing away.
    let facing = facing_first_sign(&plan, 2.5);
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

#[test]
fn a_fine_camera_is_triggered_at_640_pixels_with_its_lines_in_its_own_pixels() {
    let plan = hospital();
    let places: Vec<String> = plan.places.iter().map(|p| p.name.clone()).collect();
    let mut renderer = SceneRenderer::classic();
    let facing = facing_first_sign(&plan, 2.5);
    let coarse = renderer.render(&plan, &CameraIntrinsics::default(), &facing, &[]);
    let fine_k = CameraIntrinsics::from_hfov(1280, 960, 90.0);
    let fine = renderer.render(&plan, &fine_k, &facing, &[]);
    let mut trigger = SignTrigger::new(OcrEngine::load(&models()).unwrap(), places.clone());
    let at_640 = trigger.decide(&coarse.rgb).unwrap();
    let mut trigger = SignTrigger::new(OcrEngine::load(&models()).unwrap(), places);
    let scaled = trigger.decide_at_most(&fine.rgb, 640).unwrap();
    assert!(scaled.fire, "{}", scaled.reason);
    let names = |d: &signnav::perception::trigger::TriggerDecision| {
        let mut n: Vec<String> = d.places_seen.iter().map(|p| p.place.clone()).collect();
        n.sort();
        n.dedup();
        n
    };
    // (A resampled frame is not the frame rendered small: a name may be missed.)
    let (seen, seen_at_640) = (names(&scaled), names(&at_640));
    assert!(
        seen.len() >= 3 && seen.iter().all(|n| seen_at_640.contains(n)),
        "{seen:?} vs {seen_at_640:?}"
    );
    // The legible lines lie where the 640-pixel frame has them, at twice the coordinates.
    let legible = |d: &signnav::perception::trigger::TriggerDecision| -> Vec<[f32; 4]> {
        d.lines
            .iter()
            .filter(|l| l.confidence >= 0.8)
            .map(|l| l.bounds_px())
            .collect()
    };
    let coarse_lines = legible(&at_640);
    assert!(!coarse_lines.is_empty());
    for a in legible(&scaled) {
        let best = coarse_lines
            .iter()
            .map(|c| iou(a.map(f64::from), c.map(|v| 2.0 * v)))
            .fold(0.0, f64::max);
        assert!(
            best > 0.6,
            "{a:?}: best IoU {best:.2} with {coarse_lines:?} x 2"
        );
    }
    // A frame no wider than the limit is decided as it is.
    let mut trigger = SignTrigger::new(
        OcrEngine::load(&models()).unwrap(),
        plan.places.iter().map(|p| p.name.clone()).collect(),
    );
    let same = trigger.decide_at_most(&coarse.rgb, 640).unwrap();
    assert_eq!(
        same.lines.iter().map(|l| l.quad_px).collect::<Vec<_>>(),
        at_640.lines.iter().map(|l| l.quad_px).collect::<Vec<_>>()
    );
}

fn iou(a: [f64; 4], b: [f32; 4]) -> f64 {
    let b = b.map(f64::from);
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let i = w * h;
    i / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - i)
}

#[test]
fn the_builtin_detector_finds_rendered_boards_and_ignores_blank_panels() {
    use signnav::perception::detect::{BoardDetector, SignDetector};
    let plan = hospital();
    let mut detector = BoardDetector::new(OcrEngine::load(&models()).unwrap());
    let k = CameraIntrinsics::default();
    let mut renderer = SceneRenderer::classic();
    let mut checked = 0;
    for (i, sign) in plan.signs.iter().enumerate().step_by(5).take(5) {
        let f = sign.facing_deg.to_radians();
        let standoff = 1.6 + 0.3 * (i % 3) as f64;
        let camera = CameraPose {
            x_m: sign.x_m + standoff * f.cos(),
            y_m: sign.y_m + standoff * f.sin(),
            level: sign.level,
            heading_rad: f + std::f64::consts::PI + 0.15,
            height_m: 1.5,
        };
        // A blank panel of the same colour beside the board: a distractor.
        let right = [-f.sin(), f.cos()];
        let offset = sign.size_m[0] * 0.5 + 0.5;
        let distractor = SignFeature {
            id: -1,
            x_m: sign.x_m - right[0] * offset,
            y_m: sign.y_m - right[1] * offset,
            cues: Vec::new(),
            size_m: [0.6, 0.5],
            ..sign.clone()
        };
        let frame = renderer.render(&plan, &k, &camera, std::slice::from_ref(&distractor));
        let truth = SceneRenderer::board_bounds_px(sign, &k, &camera).unwrap();
        let fake = SceneRenderer::board_bounds_px(&distractor, &k, &camera);
        let detections = detector.detect(&frame.rgb).unwrap();
        let best = detections
            .iter()
            .map(|d| iou(truth, d.bbox))
            .fold(0.0, f64::max);
        assert!(
            best >= 0.5,
            "sign {}: best IoU {best:.2}, truth {truth:?}, got {detections:?}",
            sign.id
        );
        if let Some(fake) = fake {
            for d in &detections {
                assert!(
                    iou(fake, d.bbox) < 0.3,
                    "sign {}: the blank panel was detected: {d:?}",
                    sign.id
                );
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 5);
}

fn test_model(name: &str) -> PathBuf {
    let path = models().join("test").join(name);
    assert!(
        path.is_file(),
        "{} missing: run `bash scripts/fetch_models.sh`",
        path.display()
    );
    path
}

#[test]
fn the_onnx_detector_adapter_feeds_the_prompt_and_decodes_boxes() {
    use signnav::perception::detect::{
        OnnxBoxLayout, OnnxDetector, OnnxDetectorConfig, SignDetector,
    };
    let config = OnnxDetectorConfig {
        model: test_model("tiny_detector.onnx"),
        image_input: "pixel_values".into(),
        input_width: 64,
        input_height: 48,
        prompt_token_ids: vec![101, 2183, 1012, 102],
        text_input: Some("input_ids".into()),
        text_mask_input: Some("attention_mask".into()),
        boxes_output: "boxes".into(),
        scores_output: "logits".into(),
        box_layout: OnnxBoxLayout::CxcywhNormalized,
        scores_are_logits: true,
        score_threshold: 0.5,
        ..OnnxDetectorConfig::default()
    };
    let mut detector = OnnxDetector::load(&models(), config.clone()).unwrap();
    // The model scores box 0 high on bright images and box 1 high on dark ones.
    let bright = detector
        .detect(&RgbImage::from_pixel(640, 480, Rgb([255, 255, 255])))
        .unwrap();
    assert_eq!(bright.len(), 1, "{bright:?}");
    let b = bright[0].bbox;
    assert!(
        (b[0] - 192.0).abs() < 1e-3 && (b[1] - 168.0).abs() < 1e-3,
        "{b:?}"
    );
    assert!(
        (b[2] - 448.0).abs() < 1e-3 && (b[3] - 312.0).abs() < 1e-3,
        "{b:?}"
    );
    assert!(bright[0].score > 0.99);
    let dark = detector.detect(&RgbImage::new(640, 480)).unwrap();
    assert_eq!(dark.len(), 1);
    assert!((dark[0].bbox[0] - 96.0).abs() < 1e-3, "{:?}", dark[0]);
    // Wrong tensor names are clear errors.
    let bad = OnnxDetectorConfig {
        scores_output: "scores".into(),
        ..config
    };
    let err = OnnxDetector::load(&models(), bad)
        .unwrap()
        .detect(&RgbImage::new(64, 48))
        .unwrap_err();
    assert!(err.to_string().contains("scores"), "{err}");
}

#[test]
fn the_monocular_depth_adapter_maps_the_output_to_metres_at_image_size() {
    use signnav::perception::mono_depth::{DepthOutput, MonoDepth, MonoDepthConfig};
    let config = MonoDepthConfig {
        model: test_model("tiny_depth.onnx"),
        input: "image".into(),
        output: "depth".into(),
        input_width: 32,
        input_height: 24,
        mean: [0.0; 3],
        std: [1.0; 3],
        output_kind: DepthOutput::Metric,
        scale: 1.0,
        shift: 0.0,
    };
    let mut model = MonoDepth::load(&models(), config.clone()).unwrap();
    // The model says depth = 2 + 3 * grey (grey in 0..1): a grey of 0.5 is 3.5 m.
    let image = RgbImage::from_pixel(160, 120, Rgb([255, 0, 127]));
    let depth = model.estimate(&image).unwrap();
    assert_eq!(depth.size(), (160, 120));
    let expected = 2.0 + 3.0 * ((1.0 + 0.0 + 127.0 / 255.0) / 3.0);
    assert!((depth.depth_m(80, 60).unwrap() - expected).abs() < 1e-4);
    // Inverse depth: 1 / (scale * y + shift).
    let mut inverse = MonoDepth::load(
        &models(),
        MonoDepthConfig {
            output_kind: DepthOutput::InverseDepth,
            scale: 0.5,
            shift: 0.0,
            ..config
        },
    )
    .unwrap();
    let d = inverse.estimate(&image).unwrap().depth_m(10, 10).unwrap();
    assert!((d - 1.0 / (0.5 * expected)).abs() < 1e-4, "{d}");
    // A missing model is an error naming the fix.
    let missing = MonoDepth::load(&models(), MonoDepthConfig::default())
        .err()
        .unwrap();
    assert!(missing.to_string().contains("fetch_models.sh"), "{missing}");
}

#[test]
fn a_mission_runs_the_real_chain_on_rendered_frames() {
    use std::process::{Command, Stdio};
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let signnav = env!("CARGO_BIN_EXE_signnav");
    let mut server = Command::new(signnav)
        .args([
            "vlm-replay",
            "-q",
            "--port",
            "0",
            "--map",
            "maps/hospital.geojson",
        ])
        .current_dir(&root)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut url = String::new();
    {
        use std::io::BufRead;
        let stdout = server.stdout.take().unwrap();
        std::io::BufReader::new(stdout).read_line(&mut url).unwrap();
    }
    let frames = tempfile::tempdir().unwrap();
    let report = tempfile::NamedTempFile::new().unwrap();
    let out = Command::new(signnav)
        .args([
            "mission",
            "-q",
            "--goal",
            "Tower B",
            "--perception",
            "rendered",
            "--samples",
            "1",
            // Several boards through the chain, not only the first one.
            "--read-every-board",
        ])
        .arg("--endpoint")
        .arg(format!("{}/v1", url.trim()))
        .arg("--frames-dir")
        .arg(frames.path())
        .arg("--report")
        .arg(report.path())
        .env("SIGNNAV_MODELS", models())
        .current_dir(&root)
        .output()
        .unwrap();
    let _ = server.kill();
    let _ = server.wait();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.path()).unwrap()).unwrap();
    assert_eq!(r["success"], true, "{r}");
    assert_eq!(r["perception"], "rendered+vlm");
    let rendered = &r["rendered"];
    assert!(rendered["fired"].as_u64().unwrap() >= 2, "{rendered}");
    assert!(rendered["crops"].as_u64().unwrap() >= 2, "{rendered}");
    assert!(r["signs_read"].as_u64().unwrap() >= 2, "{r}");
    // Boards reach the core by tracker id; every crop read is counted as a floor-plan
    // sign or as a board that is none.
    assert!(
        rendered["board_tracks"].as_u64().unwrap() >= 2,
        "{rendered}"
    );
    assert_eq!(
        rendered["reads_of_matched_signs"].as_u64().unwrap()
            + rendered["reads_of_unmatched_boards"].as_u64().unwrap(),
        rendered["crops"].as_u64().unwrap(),
        "{rendered}"
    );
    // The crops went as pixels only: the replay server found its answers by reading
    // them, none by a floor-plan key (a crop it cannot read is a failed request, as a
    // VLM's unusable answer would be).
    let by = &r["vlm"]["answered_by"];
    assert!(by["image-content"].as_u64().unwrap_or(0) >= 2, "{by}");
    assert!(by.get("key").is_none(), "{by}");
    let requests = r["vlm"]["requests"].as_u64().unwrap();
    let failed = r["vlm"]["failed_requests"].as_u64().unwrap();
    assert!(failed < requests, "{}", r["vlm"]);
    // What the robot saw is on disk: frames, depth, and every crop it parsed.
    let names: Vec<String> = std::fs::read_dir(frames.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let crops = names.iter().filter(|n| n.ends_with("_crop.png")).count();
    assert_eq!(crops as u64, rendered["crops"].as_u64().unwrap());
    assert!(names.iter().any(|n| n.ends_with("_depth_mm.png")));
    // Each crop is a board: mostly one colour, its panel's (boards differ in colour).
    let crop_name = names.iter().find(|n| n.ends_with("_crop.png")).unwrap();
    let crop = image::open(frames.path().join(crop_name))
        .unwrap()
        .to_rgb8();
    let mut counts = std::collections::HashMap::new();
    for p in crop.pixels() {
        *counts.entry(p.0).or_insert(0usize) += 1;
    }
    let panel = counts.values().copied().max().unwrap_or(0);
    assert!(
        panel * 5 > (crop.width() * crop.height()) as usize * 2,
        "{crop_name}"
    );

    // Same flags, same report, but for the wall-clock measurements (latencies).
    let again = tempfile::NamedTempFile::new().unwrap();
    let out = Command::new(signnav)
        .args([
            "mission",
            "-q",
            "--goal",
            "Tower B",
            "--perception",
            "rendered",
            "--samples",
            "1",
        ])
        .args(["--parser", "recorded", "--report"])
        .arg(again.path())
        .env("SIGNNAV_MODELS", models())
        .current_dir(&root)
        .output()
        .unwrap();
    assert!(out.status.code().is_some());
    let third = tempfile::NamedTempFile::new().unwrap();
    Command::new(signnav)
        .args([
            "mission",
            "-q",
            "--goal",
            "Tower B",
            "--perception",
            "rendered",
            "--samples",
            "1",
        ])
        .args(["--parser", "recorded", "--report"])
        .arg(third.path())
        .env("SIGNNAV_MODELS", models())
        .current_dir(&root)
        .output()
        .unwrap();
    let strip = |path: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        v["rendered"]["trigger_ms_median"] = serde_json::Value::Null;
        v
    };
    let (a, b) = (strip(again.path()), strip(third.path()));
    assert_eq!(a["perception"], "rendered+recorded");
    assert_eq!(
        a, b,
        "rendered missions must be deterministic but for timings"
    );

    // Rendered perception without a parser endpoint: a clear error, exit 2.
    let out = Command::new(signnav)
        .args(["mission", "-q", "--perception", "rendered"])
        .current_dir(&root)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--endpoint"));
}

/// `detect` over several images: one bad image costs only its own results.
#[test]
fn detect_reports_each_failed_image_and_keeps_the_others() {
    let _ = models();
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("board.png");
    // A camera frame 1.8 m in front of one of the hospital's boards.
    let plan = hospital();
    let sign = &plan.signs[0];
    let f = sign.facing_deg.to_radians();
    let camera = CameraPose {
        x_m: sign.x_m + 1.8 * f.cos(),
        y_m: sign.y_m + 1.8 * f.sin(),
        level: sign.level,
        heading_rad: f + std::f64::consts::PI,
        height_m: 1.5,
    };
    let frame = SceneRenderer::new().render(&plan, &CameraIntrinsics::default(), &camera, &[]);
    frame.rgb.save(&good).unwrap();
    let bad = dir.path().join("broken.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nbroken").unwrap();
    let out_json = dir.path().join("out.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "detect",
            good.to_str().unwrap(),
            bad.to_str().unwrap(),
            "--out",
        ])
        .arg(&out_json)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("broken.png"), "{stderr}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    let items = written.as_array().unwrap();
    assert!(!items.is_empty(), "the good image's detections were lost");
    assert!(items.iter().all(|d| d["image"] == "board.png"));
}

/// The replay server's stand-in VLM reads a crop by its pixels: crops the ROS mission took
/// of board 5005 from 1.8 m and 2 m (OCR misreads letters of them: "WARD5",
/// "CUMMUNITY HnsBTA") name that board, not board 5024, which shares three of its names.
#[test]
fn the_replay_server_reads_a_small_misread_crop_as_its_board() {
    use std::process::{Command, Stdio};
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let signnav = env!("CARGO_BIN_EXE_signnav");
    let mut server = Command::new(signnav)
        .args([
            "vlm-replay",
            "-q",
            "--port",
            "0",
            "--map",
            "maps/hospital.geojson",
        ])
        .env("SIGNNAV_MODELS", models())
        .current_dir(&root)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut url = String::new();
    {
        use std::io::BufRead;
        let stdout = server.stdout.take().unwrap();
        std::io::BufReader::new(stdout).read_line(&mut url).unwrap();
    }
    let mut outcomes = Vec::new();
    for crop in ["hospital_5005_from_2m.png", "hospital_5005_near.png"] {
        let out = Command::new(signnav)
            .args(["parse", "-q", "--samples", "1", "--timeout-s", "30"])
            .arg("--endpoint")
            .arg(format!("{}/v1", url.trim()))
            .arg(root.join("fixtures/crops").join(crop))
            .current_dir(&root)
            .output()
            .unwrap();
        outcomes.push((crop, out));
    }
    let _ = server.kill();
    let _ = server.wait();
    for (crop, out) in outcomes {
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{crop}: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Board 5005's recorded reading names Community Hospital; 5024's does not.
        assert!(stdout.contains("COMMUNITY"), "{crop}: {stdout}");
    }
}

/// A word of a place name on its own ("TOWER", "VISITOR", as OCR reads a board cut by the
/// frame or a banner) names none of the places it begins: "Tower A", "Tower B", "Tower C"
/// and "Visitor Lift Lobby A" differ in an identifier the frame did not show. The whole
/// name still matches.
#[test]
fn the_trigger_does_not_take_a_partial_name_for_a_place_with_an_identifier() {
    let plan = hospital();
    let places: Vec<String> = plan.places.iter().map(|p| p.name.clone()).collect();
    let mut trigger = SignTrigger::new(OcrEngine::load(&models()).unwrap(), places);
    let partial = on_wall(
        &render_board(&board(&["TOWER", "VISITOR"], [1.6, 0.6]), 900),
        90,
    );
    let decision = trigger.decide(&partial).unwrap();
    let read: Vec<&str> = decision.lines.iter().map(|l| l.text.as_str()).collect();
    assert!(
        read.iter().any(|t| t.contains("TOWER")) && read.iter().any(|t| t.contains("VISITOR")),
        "OCR read {read:?}"
    );
    assert!(
        decision.places_seen.is_empty(),
        "partial names matched {:?}",
        decision
            .places_seen
            .iter()
            .map(|p| (&p.place, &p.text, p.score))
            .collect::<Vec<_>>()
    );
    trigger.reset();
    let whole = on_wall(
        &render_board(
            &board(&["TOWER B", "VISITOR LIFT LOBBY A"], [1.6, 0.6]),
            900,
        ),
        90,
    );
    let decision = trigger.decide(&whole).unwrap();
    let seen: Vec<&str> = decision
        .places_seen
        .iter()
        .map(|p| p.place.as_str())
        .collect();
    assert!(
        seen.contains(&"Tower B")
            && seen.contains(&"Visitor Lift Lobby A")
            && !seen.contains(&"Tower A"),
        "{seen:?}"
    );
}

/// A tall board read head-on: the detected box (what the crop is cut from) reaches its top
/// and bottom lines, so no line of the sign is lost to the crop.
#[test]
fn the_crop_of_a_tall_board_keeps_its_top_and_bottom_lines() {
    use signnav::perception::detect::{BoardDetector, SignDetector};
    let plan = hospital();
    let mut detector = BoardDetector::new(OcrEngine::load(&models()).unwrap());
    let k = CameraIntrinsics::default();
    let mut renderer = SceneRenderer::classic();
    let mut tall: Vec<&SignFeature> = plan.signs.iter().filter(|s| s.cues.len() >= 6).collect();
    tall.sort_by_key(|s| std::cmp::Reverse(s.cues.len()));
    assert!(tall.len() >= 3);
    for sign in tall {
        let f = sign.facing_deg.to_radians();
        // Where the servo takes the robot to read it: the board as large as fits the frame.
        let plane = signnav::world::SignPlane {
            centroid_m: [sign.x_m, sign.y_m, sign.height_m],
            normal: [f.cos(), f.sin(), 0.0],
            width_m: sign.size_m[0],
            height_m: sign.size_m[1],
        };
        let options = signnav::servo::ServoOptions::default();
        let vp = signnav::servo::canonical_viewpoint(&plane, &k, &options).unwrap();
        let camera = CameraPose {
            x_m: vp.x_m,
            y_m: vp.y_m,
            level: sign.level,
            heading_rad: vp.heading_rad,
            height_m: options.camera_height_m,
        };
        let frame = renderer.render(&plan, &k, &camera, &[]);
        let truth = SceneRenderer::board_bounds_px(sign, &k, &camera).unwrap();
        let detections = detector.detect(&frame.rgb).unwrap();
        let best = detections
            .iter()
            .max_by(|a, b| iou(truth, a.bbox).total_cmp(&iou(truth, b.bbox)))
            .unwrap_or_else(|| panic!("sign {}: nothing detected", sign.id));
        let row_px = (truth[3] - truth[1]) / sign.cues.len() as f64;
        let [_, top, _, bottom] = best.bbox.map(f64::from);
        assert!(
            top <= truth[1] + 0.5 * row_px && bottom >= truth[3] - 0.5 * row_px,
            "sign {} ({} lines): detected rows {top:.0}..{bottom:.0}, board {:.0}..{:.0} (a line is {row_px:.0} px)",
            sign.id,
            sign.cues.len(),
            truth[1],
            truth[3]
        );
    }
}
