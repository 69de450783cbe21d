//! `signnav eval` on the released data: the reference numbers of
//! fixtures/sign-understanding/README.md, and bad inputs reported per item.

use std::process::Command;

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// Runs signnav with `SIGNNAV_MODELS` pointing at `models`.
fn signnav_with_models(args: &[&str], models: impl AsRef<std::ffi::OsStr>) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .env("SIGNNAV_MODELS", models)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

const GT: &str = "fixtures/sign-understanding/gt_annotation.json";
const PRED: &str = "fixtures/sign-understanding/gemini-2.0-flash_recognition.json";
const EXCL: &str = "fixtures/sign-understanding/recognition-exclude-imgs.txt";

fn recognition_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "eval",
        "recognition",
        "--gt",
        GT,
        "--pred",
        PRED,
        "--exclude",
        EXCL,
        "--json",
    ];
    args.extend_from_slice(extra);
    let out = signnav(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn recognition_reproduces_the_reference_text_and_charset_symbol_cells() {
    let all = recognition_json(&["--symbol-sim", "charset"]);
    let s = &all[0];
    assert_eq!(s["signs"], 162);
    let cell = |kind: &str, field: &str| format!("{:.4}", s[kind][field].as_f64().unwrap());
    assert_eq!(
        (
            cell("text_exact", "precision"),
            cell("text_exact", "recall")
        ),
        ("0.7476".into(), "0.6492".into())
    );
    assert_eq!(
        (
            cell("text_substring", "precision"),
            cell("text_substring", "recall")
        ),
        ("0.7622".into(), "0.6620".into())
    );
    assert_eq!(s["text_exact"]["signs_succeeded"], 74);
    assert_eq!(s["text_substring"]["signs_succeeded"], 75);
    assert_eq!(
        (cell("symbol", "precision"), cell("symbol", "recall")),
        ("0.7810".into(), "0.6544".into())
    );
    assert_eq!(s["symbol"]["signs_succeeded"], 103);
    // The reference: 65 and 66 (the original's overall arithmetic, rule 6).
    assert_eq!(s["overall_exact_signs"], 65);
    assert_eq!(s["overall_substring_signs"], 66);
    assert!(
        s["problems"].as_array().unwrap().is_empty(),
        "{}",
        s["problems"]
    );
}

#[test]
fn both_prints_original_and_strict_and_the_table_reads_like_the_paper() {
    let all = recognition_json(&["--both", "--symbol-sim", "charset"]);
    assert_eq!(all.as_array().unwrap().len(), 2);
    assert_eq!(all[0]["rules"], "original");
    assert_eq!(all[1]["rules"], "strict");
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        GT,
        "--pred",
        PRED,
        "--exclude",
        EXCL,
        "--symbol-sim",
        "charset",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("precision") && text.contains("0.7476") && text.contains("char-set Jaccard"),
        "{text}"
    );
}

fn full_pipeline(symbol_sim: &str) -> serde_json::Value {
    let out = signnav_with_models(
        &[
            "eval",
            "full-pipeline",
            "--gt",
            GT,
            "--matched",
            "fixtures/sign-understanding/gdino_gemini_fullpipeline_matched.json",
            "--exclude",
            "fixtures/sign-understanding/full-pipeline-exclude-imgs.txt",
            "--symbol-sim",
            symbol_sim,
            "--json",
        ],
        models(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn full_pipeline_reproduces_69_of_174_and_69_of_175() {
    let s = full_pipeline("minilm");
    assert_eq!(
        (
            s["understood"].as_u64(),
            s["matched_detections"].as_u64(),
            s["readable_ground_truth_signs"].as_u64()
        ),
        (Some(69), Some(174), Some(175))
    );
    // The reference pairs symbols by MiniLM; with char-set Jaccard one sign
    // (IMG_6551_frame_0019) pairs its symbols differently and falls.
    assert_eq!(full_pipeline("charset")["understood"], 68);
}

#[test]
fn bad_items_are_counted_not_skipped_or_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt.json");
    let pred = dir.path().join("pred.json");
    std::fs::write(
        &gt,
        r#"[{"imagePath": "A.jpg", "annotation": [{"objectID": 0, "text labels": {"TOWER B": "left", "X": 5}}]}, {"annotation": []}]"#,
    )
    .unwrap();
    std::fs::write(
        &pred,
        r#"[{"frame_path": "p/A_0.jpg", "voted response": "{'T': {'TOWERB': 'LEFT'}"},
            {"frame_path": "p/B_0.jpg", "voted response": "{'T': {}}"},
            {"voted response": "{}"}]"#,
    )
    .unwrap();
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let problems: Vec<String> = s[0]["problems"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| format!("{}: {}", p["item"], p["problem"]))
        .collect();
    let all = problems.join("\n");
    for expected in [
        "missing imagePath",
        "not a label",
        "unparsable answer",
        "missing frame_path",
        "without ground truth",
        "no prediction",
    ] {
        assert!(all.contains(expected), "no {expected:?} in:\n{all}");
    }
    let missing = signnav(&[
        "eval",
        "recognition",
        "--gt",
        "no/such.json",
        "--pred",
        pred.to_str().unwrap(),
    ]);
    assert_eq!(missing.status.code(), Some(2));
}

#[test]
fn the_shipped_noisy_model_is_the_calibration_of_the_released_answers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("model.json");
    let run = signnav(&[
        "eval",
        "calibrate",
        "--gt",
        GT,
        "--pred",
        PRED,
        "--exclude",
        EXCL,
        "--source",
        "Gemini-2.0-Flash: released recognition answers of the sign-understanding benchmark (162 signs), by signnav eval calibrate",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let fresh: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let shipped: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/perception/gemini-2.0-flash.json"
        ))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(
        fresh, shipped,
        "regenerate fixtures/perception/gemini-2.0-flash.json with signnav eval calibrate"
    );
    assert_eq!(
        signnav::sim::noisy_perception::NoiseRates::default().perfect_reading_rate,
        fresh["perfect_reading_rate"].as_f64().unwrap()
    );
    // 66 of 162 signs fully right; text cues on the others dropped about a quarter of the time.
    assert!((fresh["perfect_reading_rate"].as_f64().unwrap() - 66.0 / 162.0).abs() < 1e-3);
    let drop = fresh["text"]["drop_rate"].as_f64().unwrap();
    assert!((0.2..0.3).contains(&drop), "{drop}");
}

#[test]
fn a_calibrated_model_is_what_a_mission_reads_with() {
    // The model calibrate writes is the one noisy perception reads: the shipped one,
    // loaded from its file, gives the mission the default model gives.
    let mission = |extra: &[&str]| {
        let mut args = vec![
            "mission",
            "--map",
            "maps/mall.geojson",
            "--goal",
            "Taxi Stand",
            "--seed",
            "6",
            "--report",
            "-",
        ];
        args.extend_from_slice(extra);
        signnav(&args)
    };
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/perception/gemini-2.0-flash.json"
    );
    let default = mission(&[]);
    let loaded = mission(&["--perception-model", shipped]);
    assert!(
        loaded.status.success(),
        "{}",
        String::from_utf8_lossy(&loaded.stderr)
    );
    assert!(
        loaded.stdout == default.stdout,
        "the shipped model loaded reads otherwise"
    );
    // A different model reads differently: no reading fully right, every cue dropped.
    let dir = tempfile::tempdir().unwrap();
    let perfect = dir.path().join("blind.json");
    let mut model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shipped).unwrap()).unwrap();
    model["perfect_reading_rate"] = 0.0.into();
    model["text"]["drop_rate"] = 1.0.into();
    model["symbol"]["drop_rate"] = 1.0.into();
    model["hallucination_rate"] = 0.0.into();
    std::fs::write(&perfect, model.to_string()).unwrap();
    let read = mission(&["--perception-model", perfect.to_str().unwrap()]);
    let report: serde_json::Value = serde_json::from_slice(&read.stdout).expect("a report");
    let read_cues = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "sign_read")
        .map(|e| e["detail"].as_str().unwrap().to_string())
        .collect::<Vec<_>>();
    assert!(!read_cues.is_empty(), "no board read: {report}");
    assert!(
        read_cues.iter().all(|d| d.contains(": 0 cues")),
        "{read_cues:?}"
    );
    // A rate that is no share, or a model for another reader, is refused up front.
    model["text"]["drop_rate"] = 1.5.into();
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, model.to_string()).unwrap();
    let refused = mission(&["--perception-model", broken.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("text.drop_rate is 1.5"), "{err}");
    let other = mission(&["--perception", "oracle", "--perception-model", shipped]);
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("not of oracle"));
}

#[test]
fn detection_matches_pycocotools_within_1e_9() {
    let out = signnav(&[
        "eval",
        "detection",
        "--gt",
        "fixtures/coco/gt.json",
        "--pred",
        "fixtures/coco/pred.json",
        "--box-format",
        "xyxy",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ours: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let expected: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/coco/expected.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let expected = expected["metrics"].as_array().unwrap();
    assert_eq!(expected.len(), 48);
    for m in expected {
        let mine = ours["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| {
                x["iou"] == m["iou"] && x["area"] == m["area"] && x["max_dets"] == m["max_dets"]
            })
            .unwrap_or_else(|| panic!("missing {m}"));
        for key in ["ap", "ar"] {
            let (a, b) = (mine[key].as_f64().unwrap(), m[key].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9, "{key} {m}: {a} vs {b}");
        }
    }
    // The box format is never guessed.
    let missing = signnav(&[
        "eval",
        "detection",
        "--gt",
        "fixtures/coco/gt.json",
        "--pred",
        "fixtures/coco/pred.json",
    ]);
    assert_eq!(missing.status.code(), Some(2));
    // Reading the same boxes as if they were cxcywh gives other numbers.
    let wrong = signnav(&[
        "eval",
        "detection",
        "--gt",
        "fixtures/coco/gt.json",
        "--pred",
        "fixtures/coco/pred.json",
        "--box-format",
        "cxcywh",
        "--json",
    ]);
    let wrong: serde_json::Value = serde_json::from_slice(&wrong.stdout).unwrap();
    assert_ne!(wrong["metrics"], ours["metrics"]);
}

/// Needs the model files: `bash scripts/fetch_models.sh` (the test command runs it).
fn models() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/models");
    assert!(
        dir.join(signnav::eval::embedding::MODEL_FILE).is_file(),
        "model files missing in {}: run `bash scripts/fetch_models.sh` (scripts/test.sh does)",
        dir.display()
    );
    dir
}

#[test]
fn minilm_symbol_cells_match_the_reference() {
    let dir = models();
    let out = signnav_with_models(
        &[
            "eval",
            "recognition",
            "--gt",
            GT,
            "--pred",
            PRED,
            "--exclude",
            EXCL,
            "--symbol-sim",
            "minilm",
            "--json",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &s[0];
    assert_eq!(s["symbol_similarity"], "minilm");
    // Reference (README): 0.7847 / 0.6575 / 104 of 162; within 0.005.
    assert!(
        (s["symbol"]["precision"].as_f64().unwrap() - 0.7847).abs() < 0.005,
        "{}",
        s["symbol"]
    );
    assert!(
        (s["symbol"]["recall"].as_f64().unwrap() - 0.6575).abs() < 0.005,
        "{}",
        s["symbol"]
    );
    assert!(
        (s["symbol"]["signs_succeeded"].as_i64().unwrap() - 104).abs() <= 1,
        "{}",
        s["symbol"]
    );
    // Text cells do not depend on the symbol similarity.
    assert_eq!(
        format!("{:.4}", s["text_exact"]["precision"].as_f64().unwrap()),
        "0.7476"
    );
    // Overall per-sign success: exactly the reference's 65 and 66 of 162.
    assert_eq!(s["overall_exact_signs"], 65);
    assert_eq!(s["overall_substring_signs"], 66);
}

#[test]
fn sentence_embeddings_rank_near_synonyms_first() {
    let mut e = signnav::eval::embedding::SentenceEmbedder::load(&models()).unwrap();
    let same = e
        .similarity("symbol of TOILET", "symbol of TOILETS")
        .unwrap();
    let other = e
        .similarity("symbol of TOILET", "symbol of PASSENGERLIFTS")
        .unwrap();
    assert!(same > 0.9 && other < 0.6 && same > other, "{same} {other}");
    let v = e.embed("symbol of TAXI").unwrap();
    assert_eq!(v.len(), 384);
    assert!((v.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);
}

#[test]
fn the_default_uses_minilm_when_fetched_and_says_when_it_falls_back() {
    let dir = models();
    let with = signnav_with_models(
        &[
            "eval",
            "recognition",
            "--gt",
            GT,
            "--pred",
            PRED,
            "--exclude",
            EXCL,
        ],
        &dir,
    );
    assert!(String::from_utf8_lossy(&with.stdout).contains("all-MiniLM-L6-v2"));
    let empty = tempfile::tempdir().unwrap();
    let without = signnav_with_models(
        &[
            "eval",
            "recognition",
            "--gt",
            GT,
            "--pred",
            PRED,
            "--exclude",
            EXCL,
        ],
        empty.path(),
    );
    assert!(without.status.success());
    assert!(String::from_utf8_lossy(&without.stdout).contains("char-set Jaccard"));
    assert!(String::from_utf8_lossy(&without.stderr).contains("falls back"));
}

#[test]
fn a_missing_model_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let err = signnav::eval::embedding::SentenceEmbedder::load(dir.path())
        .err()
        .expect("no models there")
        .to_string();
    assert!(err.contains("scripts/fetch_models.sh"), "{err}");
    let out = signnav_with_models(
        &[
            "eval",
            "recognition",
            "--gt",
            GT,
            "--pred",
            PRED,
            "--symbol-sim",
            "minilm",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fetch_models.sh"));
}
