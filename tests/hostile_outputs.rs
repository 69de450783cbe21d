//! Where a run's outputs go when that place is hostile: a full or closed stdout, an output
//! path that is also an input, a path found bad only after the work. Every such run ends
//! with a one-line error and a nonzero exit, never a panic, never a lost or overwritten
//! file. (Issue "Hostile inputs, round 3".)

mod common;

use common::{root, signnav_to, Stdout};
use std::time::{Duration, Instant};

const SIGN: &str = "fixtures/real_signs/crops/umn_b_0320_0.jpg";

/// Every subcommand that prints on stdout, with arguments that make it print.
fn printing_commands() -> Vec<Vec<&'static str>> {
    let mut commands = vec![
        vec!["--help"],
        vec!["--version"],
        vec!["mission", "--help"],
        vec!["map", "places", "maps/hospital.geojson"],
        vec!["map", "check", "maps/hospital.geojson"],
        vec!["completions", "bash"],
        vec!["tree", "show"],
        vec!["-q", "mission", "--report", "-"],
        vec!["-q", "bench", "--episodes", "2", "--maps", "maps"],
        vec![
            "eval",
            "recognition",
            "--gt",
            "fixtures/sign-understanding/gt_annotation.json",
            "--pred",
            "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
        ],
        vec![
            "eval",
            "detection",
            "--gt",
            "fixtures/coco/gt.json",
            "--pred",
            "fixtures/coco/pred.json",
            "--box-format",
            "xyxy",
        ],
    ];
    if cfg!(feature = "onnx") {
        commands.extend([
            vec!["-q", "read", SIGN],
            vec!["-q", "read", "--json", SIGN],
            vec!["ocr", SIGN],
            vec!["trigger", SIGN],
        ]);
    }
    commands
}

/// A full stdout (`> /dev/full`) is an exit 1 with one line naming stdout, for every
/// subcommand that prints; it was a panic ("failed printing to stdout", exit 101), and
/// `--help` said nothing and exited 0.
#[test]
fn a_full_stdout_is_an_exit_1_with_one_line_for_every_printing_command() {
    for args in printing_commands() {
        // The command prints something when it can: otherwise this test proves nothing.
        let fine = signnav_to(Stdout::Piped, &args);
        assert!(
            !fine.stdout.is_empty() && fine.status.code().is_some_and(|c| c <= 1),
            "{args:?} printed nothing or failed: {}",
            String::from_utf8_lossy(&fine.stderr)
        );
        let full = signnav_to(Stdout::Full, &args);
        let stderr = String::from_utf8_lossy(&full.stderr);
        assert_eq!(full.status.code(), Some(1), "{args:?}: {stderr}");
        let last = stderr.lines().last().unwrap_or_default();
        assert!(
            last.starts_with("error: writing to stdout:") && !stderr.contains("panicked"),
            "{args:?}: {stderr}"
        );
    }
}

/// A closed stdout (`>&-`) is never a silent success: an output that is stdout is refused
/// before the run (exit 2), and anything printed later is an exit 1.
#[test]
fn a_closed_stdout_is_refused_not_silently_discarded() {
    let report = signnav_to(Stdout::Closed, &["-q", "mission", "--report", "-"]);
    let stderr = String::from_utf8_lossy(&report.stderr);
    assert_eq!(report.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--report -: stdout is closed"), "{stderr}");
    for args in [
        vec!["--help"],
        vec!["map", "check", "maps/hospital.geojson"],
    ] {
        let out = signnav_to(Stdout::Closed, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("stdout is closed"), "{args:?}: {stderr}");
    }
    // A run that prints nothing on stdout does not care that it is closed.
    let quiet = signnav_to(Stdout::Closed, &["-q", "mission"]);
    assert_eq!(quiet.status.code(), Some(0));
}

/// An output that is also an input of the run, or another output of it, is refused
/// before the run (exit 2), and the input is left as it was.
#[test]
fn an_output_that_is_an_input_or_another_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("plan.geojson");
    std::fs::copy(root().join("maps/hospital.geojson"), &map).unwrap();
    let image = dir.path().join("sign.jpg");
    std::fs::copy(root().join(SIGN), &image).unwrap();
    let rec = dir.path().join("run.jsonl");
    let recorded = signnav_to(
        Stdout::Piped,
        &[
            "-q",
            "mission",
            "--goal",
            "Tower B",
            "--map",
            map.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    assert_eq!(recorded.status.code(), Some(0));
    let before: Vec<Vec<u8>> = [&map, &image, &rec]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let (m, i, r) = (
        map.to_str().unwrap(),
        image.to_str().unwrap(),
        rec.to_str().unwrap(),
    );
    // The same file by another spelling counts too.
    let m_spelt = format!("{}/./plan.geojson", dir.path().display());
    let x = dir.path().join("x.json");
    let x = x.to_str().unwrap();
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["-q", "mission", "--record", x, "--report", x],
        vec!["-q", "mission", "--map", m, "--record", &m_spelt],
        vec!["-q", "mission", "--map", m, "--report", m],
        vec!["-q", "replay", r, "--report", r],
        vec!["-q", "replay", r, "--tick-log", r],
        vec!["map", "signage", m, "--out", m],
        vec!["map", "perturb", m, "--out", &m_spelt],
        vec!["-q", "mission", "--report", "-", "--tick-log", "-"],
    ];
    if cfg!(feature = "onnx") {
        cases.push(vec!["-q", "read", i, "--out", i]);
    }
    for args in cases {
        let out = signnav_to(Stdout::Piped, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("one would overwrite the other")
                || stderr.contains("both go to stdout"),
            "{args:?}: {stderr}"
        );
    }
    let after: Vec<Vec<u8>> = [&map, &image, &rec]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(before == after, "an input was changed");
}

/// Every output path is checked before the work: a folder that does not exist, or a file
/// where a folder goes, is an exit 2 naming the flag within seconds (a 2,000-junction
/// building used to be generated for 6.5 s before its output path was found missing).
#[test]
fn every_output_path_is_checked_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let missing = dir.path().join("no/such/out.json");
    let (f, miss) = (file.to_str().unwrap(), missing.to_str().unwrap());
    let missing_png = dir.path().join("no/such/sheet.png");
    let mut cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "--out",
            vec!["map", "generate", "--junctions", "2000", "--out", miss],
        ),
        (
            "--out",
            vec!["map", "signage", "maps/hospital.geojson", "--out", miss],
        ),
        (
            "--out",
            vec!["map", "perturb", "maps/hospital.geojson", "--out", miss],
        ),
        (
            "--out",
            vec!["-q", "bench", "--episodes", "2", "--out", miss],
        ),
        (
            "--out",
            vec![
                "eval",
                "calibrate",
                "--gt",
                "fixtures/sign-understanding/gt_annotation.json",
                "--pred",
                "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
                "--out",
                miss,
            ],
        ),
        (
            "--out",
            vec!["signs", "generate", "--count", "3", "--out", f],
        ),
        (
            "--sheet",
            vec![
                "signs",
                "generate",
                "--count",
                "3",
                "--out",
                dir.path().to_str().unwrap(),
                "--sheet",
                missing_png.to_str().unwrap(),
            ],
        ),
        (
            "--markdown",
            vec![
                "signs",
                "report",
                "fixtures/real_signs",
                "--pred",
                "fixtures/real_signs/gt_annotation.json",
                "--markdown",
                miss,
            ],
        ),
    ];
    if cfg!(feature = "onnx") {
        cases.extend([
            ("--out", vec!["-q", "read", SIGN, "--out", miss]),
            (
                "--out",
                vec!["-q", "trigger-bench", "--frames", "5", "--out", miss],
            ),
            (
                "--frames-dir",
                vec!["-q", "trigger-bench", "--frames", "5", "--frames-dir", f],
            ),
            (
                "--frames-dir",
                vec![
                    "-q",
                    "mission",
                    "--perception",
                    "rendered",
                    "--frames-dir",
                    f,
                ],
            ),
        ]);
    }
    if cfg!(all(feature = "onnx", feature = "vlm")) {
        cases.push(("--out", vec!["-q", "detect", SIGN, "--out", miss]));
    }
    for (flag, args) in cases {
        let started = Instant::now();
        let out = signnav_to(Stdout::Piped, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        // The flag and its path, as the check says them (not clap's usage line).
        let at = args.iter().position(|a| *a == flag).unwrap();
        let said = format!("error: {flag} {}:", args[at + 1]);
        assert!(stderr.starts_with(&said), "{args:?}: {stderr}");
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{args:?} took {:?} before refusing",
            started.elapsed()
        );
    }
}
