//! Inputs a hostile or careless user gives: every run ends, bad input exits 2 with the
//! reason, a run that did not do what it should exits 1. (Issue "Bounded and lossless":
//! classes 1 and 4 so far.)

mod common;

use common::signnav;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Records the default mission into `dir` and returns the recording's path.
fn record_default_mission(dir: &std::path::Path) -> PathBuf {
    let rec = dir.join("run.jsonl");
    let out = signnav(&["-q", "mission", "--record", rec.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    rec
}

#[test]
fn a_zero_time_loop_is_refused_before_it_can_freeze_a_mission() {
    let dir = tempfile::tempdir().unwrap();
    for (i, tree) in [
        r#"{"While":[{"Action":"WaitUntilAtGoal"},[{"Wait":0.0}]]}"#,
        r#"{"While":[{"Action":"WaitUntilAtGoal"},[{"Wait":1e-300}]]}"#,
        r#"{"Timeout":[0.0,{"Action":"FollowGoal"}]}"#,
        r#"{"While":[{"Action":"WaitUntilAtGoal"},[{"Wait":-1.0}]]}"#,
        r#"{"Sequence":[{"Wait":1e300}]}"#,
    ]
    .iter()
    .enumerate()
    {
        let path = dir.path().join(format!("t{i}.json"));
        std::fs::write(&path, tree).unwrap();
        let out = signnav(&[
            "-q",
            "mission",
            "--tree",
            path.to_str().unwrap(),
            "--max-time-s",
            "0.1",
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{tree}: {stderr}");
        assert!(stderr.contains("time must be"), "{tree}: {stderr}");
    }
    // The shortest allowed wait in a loop ends at the time limit.
    let path = dir.path().join("ok.json");
    std::fs::write(
        &path,
        r#"{"While":[{"Action":"WaitUntilAtGoal"},[{"Wait":0.01}]]}"#,
    )
    .unwrap();
    let out = signnav(&[
        "-q",
        "mission",
        "--tree",
        path.to_str().unwrap(),
        "--max-time-s",
        "2",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A recording is checked as the flags are: its tree, its numbers and its map name.
#[test]
fn a_hostile_recording_header_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record_default_mission(dir.path());
    let text = std::fs::read_to_string(&rec).unwrap();
    let (header, calls) = text.split_once('\n').unwrap();
    let header: serde_json::Value = serde_json::from_str(header).unwrap();
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        ("tree", serde_json::json!({"Sequence": []}), "no children"),
        ("tree", serde_json::json!({"Wait": 0.0}), "time must be"),
        ("dt_s", serde_json::json!(0.0), "dt_s"),
        ("max_time_s", serde_json::json!(-5.0), "max_time_s"),
        (
            "map",
            serde_json::json!("../../etc/passwd"),
            "not a plain name",
        ),
        ("version", serde_json::json!(1), "predates"),
    ];
    for (field, value, expect) in cases {
        let mut h = header.clone();
        h[field] = value.clone();
        let path = dir.path().join(format!("bad_{field}.jsonl"));
        std::fs::write(&path, format!("{h}\n{calls}")).unwrap();
        let out = signnav(&["-q", "replay", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{field}={value}: {stderr}");
        assert!(stderr.contains(expect), "{field}={value}: {stderr}");
    }
}

#[test]
fn a_replay_that_diverges_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record_default_mission(dir.path());
    let blind = dir.path().join("blind.json");
    std::fs::write(
        &blind,
        r#"{"Sequence": [{"While": [{"Action": "WaitUntilAtGoal"}, [{"Action": "ChooseGoal"}, {"AlwaysSucceed": {"Action": "FollowGoal"}}]]}, {"Action": "DeclareArrival"}]}"#,
    )
    .unwrap();
    let out = signnav(&[
        "-q",
        "replay",
        rec.to_str().unwrap(),
        "--tree",
        blind.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Even quiet, it says the answers came from the recording, not from a run of the tree.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("answers still come from the recording"),
        "{err}"
    );
    let same = signnav(&["-q", "replay", rec.to_str().unwrap()]);
    assert_eq!(same.status.code(), Some(0));
}

/// Counts, sizes and confident wrong answers: refused with exit 2 and the reason.
#[test]
fn counts_sizes_and_ambiguous_goals_are_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let fake_png = dir.path().join("fake.png");
    std::fs::write(&fake_png, b"\x89PNG\r\n\x1a\nthis is not an image at all").unwrap();
    let fake = fake_png.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["bench", "--episodes", "1000000000000"], "--episodes"),
        (vec!["bench", "--episodes", "0"], "--episodes"),
        (vec!["bench", "--max-time-s", "NaN"], "--max-time-s"),
        (vec!["trigger-bench", "--frames", "1000000000"], "--frames"),
        (vec!["mission", "--goal", "Tower"], "ambiguous"),
        (
            vec!["parse", "--endpoint", "http://127.0.0.1:9/v1", fake],
            "does not decode",
        ),
    ];
    for (args, expect) in cases {
        let mut full = vec!["-q"];
        full.extend(&args);
        let out = signnav(&full);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
    }
}

/// A bad output path is found before the run, not after it.
#[test]
fn bad_output_paths_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/folder/report.json");
    let as_dir = dir.path().to_str().unwrap().to_string();
    for (flag, path) in [
        ("--report", missing.to_str().unwrap().to_string()),
        ("--record", as_dir.clone()),
        ("--tick-log", missing.to_str().unwrap().to_string()),
        ("--map-out", as_dir),
    ] {
        let started = Instant::now();
        let out = signnav(&["-q", "mission", flag, &path]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {stderr}");
        assert!(stderr.contains(flag), "{flag}: {stderr}");
        assert!(started.elapsed() < Duration::from_secs(10));
    }
}

/// A key typed into the config, or pasted where a variable name goes, is refused without
/// ever being printed.
#[test]
fn keys_in_the_wrong_place_are_refused_and_never_printed() {
    let dir = tempfile::tempdir().unwrap();
    let secret = "sk-proj-TOPSECRET0123456789";
    for (i, toml) in [
        format!("model = \"m\"\napi_key = \"{secret}\"\n"),
        format!("model = \"m\"\napi_key_env = \"{secret}\"\n"),
        format!("model = \"m\"\nendpoint = 5 # {secret}\n"),
    ]
    .iter()
    .enumerate()
    {
        let path = dir.path().join(format!("vlm{i}.toml"));
        std::fs::write(&path, toml).unwrap();
        let out = signnav(&[
            "mission",
            "--perception",
            "vlm",
            "--vlm-config",
            path.to_str().unwrap(),
        ]);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(2), "{toml}: {text}");
        assert!(
            !text.contains("TOPSECRET"),
            "{toml}: the key was printed: {text}"
        );
        assert!(text.contains("VLM"), "{toml}: {text}");
    }
}

/// A key in an endpoint URL (user information or a query value), by flag or config, is
/// refused pointing to `api_key_env`, and is never printed.
#[test]
fn keys_in_an_endpoint_url_are_refused_and_never_printed() {
    let dir = tempfile::tempdir().unwrap();
    let secret = "sk-proj-TOPSECRET0123456789";
    let config = dir.path().join("vlm.toml");
    std::fs::write(
        &config,
        format!("model = \"m\"\nendpoint = \"http://127.0.0.1:9/v1?key={secret}\"\n"),
    )
    .unwrap();
    let by_flag = |endpoint: String| {
        vec![
            "-q".to_string(),
            "mission".into(),
            "--perception".into(),
            "vlm".into(),
            "--endpoint".into(),
            endpoint,
        ]
    };
    for args in [
        by_flag(format!("http://user:{secret}@127.0.0.1:9/v1")),
        by_flag(format!("http://127.0.0.1:9/v1?alt=json&api_key={secret}")),
        by_flag(format!("ftp://user:{secret}@127.0.0.1:9/v1")),
        vec![
            "-q".into(),
            "mission".into(),
            "--perception".into(),
            "vlm".into(),
            "--vlm-config".into(),
            config.to_str().unwrap().into(),
        ],
    ] {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = signnav(&refs);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(2), "{args:?}: {text}");
        assert!(!text.contains("TOPSECRET"), "the key was printed: {text}");
        if !args[5].starts_with("ftp") {
            assert!(text.contains("api_key_env"), "{args:?}: {text}");
        }
    }
}

/// Scores of nothing are not scores: swapped or empty eval inputs exit 2, and
/// `calibrate` writes no model from them.
#[test]
fn eval_refuses_inputs_that_score_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.json");
    std::fs::write(&empty, "{}").unwrap();
    let empty = empty.to_str().unwrap();
    let gt = "fixtures/sign-understanding/gt_annotation.json";
    let pred = "fixtures/sign-understanding/gemini-2.0-flash_recognition.json";
    let model = dir.path().join("model.json");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "eval",
            "recognition",
            "--gt",
            pred,
            "--pred",
            gt,
            "--symbol-sim",
            "charset",
        ],
        vec![
            "eval",
            "recognition",
            "--gt",
            gt,
            "--pred",
            empty,
            "--symbol-sim",
            "charset",
        ],
        vec![
            "eval",
            "calibrate",
            "--gt",
            gt,
            "--pred",
            empty,
            "--out",
            model.to_str().unwrap(),
        ],
        vec![
            "eval",
            "detection",
            "--gt",
            empty,
            "--pred",
            empty,
            "--box-format",
            "xyxy",
        ],
    ];
    for args in cases {
        let out = signnav(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("nothing") || stderr.contains("no sign"),
            "{args:?}: {stderr}"
        );
    }
    assert!(!model.exists(), "calibrate wrote a model from nothing");
}
