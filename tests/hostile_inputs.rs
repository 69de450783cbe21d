//! Inputs a hostile or careless user gives: every run ends, bad input exits 2 with the
//! reason, a run that did not do what it should exits 1. (Issue "Bounded and lossless":
//! classes 1 and 4 so far.)

mod common;

use common::{root, signnav};
use std::path::PathBuf;
use std::process::Command;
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

/// SIGTERM in the middle of a mission: it stops at the next tick and writes a partial
/// report; the recording streamed so far is on disk and replays.
#[test]
fn a_terminated_mission_leaves_a_partial_report_and_its_recording() {
    // A VLM endpoint that accepts connections and never answers: every parse waits out
    // its timeout, so the mission is slow enough to be stopped in the middle.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for s in listener.incoming().take(64).flatten() {
            held.push(s);
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let (report, rec, ticks) = (
        dir.path().join("report.json"),
        dir.path().join("run.jsonl"),
        dir.path().join("ticks.jsonl"),
    );
    let endpoint = format!("http://{address}/v1");
    let mut child = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "-q",
            "mission",
            "--perception",
            "vlm",
            "--endpoint",
            &endpoint,
            "--timeout-s",
            "0.3",
            "--samples",
            "1",
            "--report",
            report.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
            "--tick-log",
            ticks.to_str().unwrap(),
        ])
        .current_dir(root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the recording has lines (the mission is running), then terminate it.
    let started = Instant::now();
    while std::fs::read_to_string(&rec).map_or(0, |t| t.lines().count()) < 20 {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no recording lines"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: kill(2) on the child's pid; no memory is shared.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let stopped = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        assert!(stopped.elapsed() < Duration::from_secs(30), "did not stop");
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(report["stop_reason"], "interrupted", "{report}");
    assert_eq!(report["success"], false);
    let recorded = std::fs::read_to_string(&rec).unwrap();
    assert!(recorded.lines().count() > 20);
    assert!(recorded.ends_with('\n'), "a line was cut");
    for line in recorded.lines() {
        serde_json::from_str::<serde_json::Value>(line).unwrap();
    }
    assert!(std::fs::read_to_string(&ticks).unwrap().lines().count() > 0);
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

/// Nonsense in a floor plan or a scores' input is refused or said, never read as
/// something else: each case exits as expected and says what is wrong.
#[test]
fn nonsense_is_refused_or_said_not_read_as_something_else() {
    let dir = tempfile::tempdir().unwrap();
    let node = |id: i64, meta: serde_json::Value| {
        serde_json::json!({"type": "Feature", "properties": {"id": id, "metadata": meta},
            "geometry": {"type": "Point", "coordinates": [id as f64 * 10.0, 0.0]}})
    };
    let edge = |id: i64, a: i64, b: i64, extra: serde_json::Value| {
        let mut props = serde_json::json!({"id": id, "startid": a, "endid": b});
        props
            .as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        serde_json::json!({"type": "Feature", "properties": props,
            "geometry": {"type": "LineString", "coordinates": []}})
    };
    let plan = |features: Vec<serde_json::Value>| {
        serde_json::json!({"type": "FeatureCollection", "features": features}).to_string()
    };
    let named = |extra: serde_json::Value| {
        vec![
            node(1, serde_json::json!({"name": "A"})),
            node(2, serde_json::json!({"name": "B"})),
            edge(3, 1, 2, extra.clone()),
            edge(4, 2, 1, extra),
        ]
    };
    let cases: Vec<(&str, String, i32, &str)> = vec![
        ("empty", plan(vec![]), 2, "cannot go anywhere"),
        (
            "one node",
            plan(vec![node(1, serde_json::json!({"name": "A"}))]),
            2,
            "cannot go anywhere",
        ),
        (
            "no place",
            plan(vec![
                node(1, serde_json::json!({})),
                node(2, serde_json::json!({})),
                edge(3, 1, 2, serde_json::json!({})),
            ]),
            2,
            "no named place",
        ),
        (
            "half a level",
            plan(vec![
                node(1, serde_json::json!({"name": "A", "level": 0.5})),
                node(2, serde_json::json!({"name": "B"})),
            ]),
            2,
            "metadata.level",
        ),
        (
            "a numeric name",
            plan(vec![node(1, serde_json::json!({"name": 123}))]),
            2,
            "metadata.name",
        ),
        (
            "aliases as a string",
            plan(vec![node(
                1,
                serde_json::json!({"name": "A", "aliases": "Hall"}),
            )]),
            2,
            "metadata.aliases",
        ),
        (
            "an endless cost",
            plan(named(serde_json::json!({"cost": 1e308}))),
            2,
            "`cost`",
        ),
        (
            "a self-loop",
            plan(
                [
                    named(serde_json::json!({})),
                    vec![edge(5, 1, 1, serde_json::json!({}))],
                ]
                .concat(),
            ),
            0,
            "to itself goes nowhere",
        ),
        (
            "an empty name",
            plan(
                [
                    named(serde_json::json!({})),
                    vec![node(6, serde_json::json!({"name": " "}))],
                ]
                .concat(),
            ),
            0,
            "is no place",
        ),
    ];
    for (what, text, code, said) in cases {
        let path = dir.path().join("plan.geojson");
        std::fs::write(&path, &text).unwrap();
        let out = signnav(&["map", "check", path.to_str().unwrap()]);
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(code), "{what}: {all}");
        assert!(all.contains(said), "{what}: {all}");
    }
    // bench on a plan where no episode can be drawn: refused, not a row of NaN.
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::write(
        maps.join("noplace.geojson"),
        plan(vec![
            node(1, serde_json::json!({})),
            node(2, serde_json::json!({})),
            edge(3, 1, 2, serde_json::json!({})),
        ]),
    )
    .unwrap();
    let out = signnav(&[
        "-q",
        "bench",
        "--maps",
        maps.to_str().unwrap(),
        "--episodes",
        "3",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no episode can be drawn"), "{stderr}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    // A ground-truth direction that is no label is an input problem, counted.
    let gt: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/sign-understanding/gt_annotation.json"))
            .unwrap(),
    )
    .unwrap();
    let mut gt = gt;
    let labels = gt[0]["annotation"][0]["text labels"]
        .as_object_mut()
        .unwrap();
    let first = labels.keys().next().unwrap().clone();
    labels.insert(first, serde_json::json!("sideways"));
    let gt_path = dir.path().join("gt.json");
    std::fs::write(&gt_path, gt.to_string()).unwrap();
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        gt_path.to_str().unwrap(),
        "--pred",
        "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let scores = String::from_utf8_lossy(&out.stdout);
    assert!(
        scores.contains("sideways") && scores.contains("is no direction label"),
        "{scores}"
    );
}

/// Two images of one file name would keep one reading: refused.
#[cfg(feature = "onnx")]
#[test]
fn two_images_of_one_name_are_refused_by_read() {
    let dir = tempfile::tempdir().unwrap();
    for (sub, ext) in [("a", "jpg"), ("b", "png")] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        std::fs::copy(
            root().join("fixtures/real_signs/crops/umn_b_0320_0.jpg"),
            dir.path().join(sub).join(format!("x.{ext}")),
        )
        .unwrap();
    }
    let a = dir.path().join("a/x.jpg");
    let b = dir.path().join("b/x.png");
    let out = signnav(&["read", a.to_str().unwrap(), b.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("both read as \"x\""), "{stderr}");
}
