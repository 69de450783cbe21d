//! signnav as an installed user runs it: from a folder that is not the checkout, models in
//! the user's cache, and a recording cut short replayed to where it ends. (Issue "What a
//! user sees, round 2".)

mod common;

use common::root;
use std::process::Command;

/// Runs signnav in `dir` with `SIGNNAV_MODELS` unset and `XDG_CACHE_HOME` set to `cache`.
fn signnav_in(
    dir: &std::path::Path,
    cache: &std::path::Path,
    args: &[&str],
) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(dir)
        .env_remove("SIGNNAV_MODELS")
        .env("XDG_CACHE_HOME", cache)
        .output()
        .expect("run signnav")
}

/// Outside the checkout, with the models in `$XDG_CACHE_HOME/signnav/models`, the readers
/// find them; with none there, they exit 2 (bad setup, not "did not fire") naming the
/// three places looked in.
#[cfg(feature = "onnx")]
#[test]
fn models_are_found_in_the_user_cache_outside_the_checkout() {
    let elsewhere = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let sign = root().join("fixtures/real_signs/crops/umn_b_0320_0.jpg");
    let sign = sign.to_str().unwrap();
    for args in [
        vec!["-q", "read", sign],
        vec!["trigger", sign],
        vec!["ocr", sign],
    ] {
        let out = signnav_in(elsewhere.path(), cache.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        let user = cache.path().join("signnav/models");
        for place in ["$SIGNNAV_MODELS", "./.cache/models", user.to_str().unwrap()] {
            assert!(stderr.contains(place), "{args:?}: {stderr}");
        }
    }
    std::fs::create_dir_all(cache.path().join("signnav")).unwrap();
    std::os::unix::fs::symlink(
        root().join(".cache/models"),
        cache.path().join("signnav/models"),
    )
    .unwrap();
    let out = signnav_in(
        elsewhere.path(),
        cache.path(),
        &["-q", "read", "--json", sign],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let read: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        read["umn_b_0320_0"]
            .as_array()
            .is_some_and(|c| !c.is_empty()),
        "{read}"
    );
}

/// A recording that ends early (a run interrupted, or a file cut by a hard kill in the
/// middle of its last line) replays to its end and says so: the last line cut short is
/// left out with a warning, and the replay stops where the recording does.
#[test]
fn a_recording_cut_short_replays_to_where_it_ends() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.jsonl");
    let made = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["-q", "mission", "--record"])
        .arg(&rec)
        .current_dir(root())
        .status()
        .unwrap();
    assert!(made.success());
    let text = std::fs::read_to_string(&rec).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 40, "{} lines", lines.len());
    // Half the calls, and half of the next line without its newline.
    let kept = lines.len() / 2;
    let cut = format!(
        "{}\n{}",
        lines[..kept].join("\n"),
        &lines[kept][..lines[kept].len() / 2]
    );
    let short = dir.path().join("short.jsonl");
    std::fs::write(&short, cut).unwrap();
    let report = dir.path().join("report.json");
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["replay"])
        .arg(&short)
        .arg("--report")
        .arg(&report)
        .current_dir(root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("line {}, the last, was cut short", kept + 1)),
        "{stderr}"
    );
    assert!(stderr.contains("the recording ends at t ="), "{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(report["stop_reason"], "interrupted", "{report}");
    assert_eq!(out.status.code(), Some(1));
}

/// A reader that never answers does not hide behind the mission's success: the run's last
/// line says how many of its requests the reader answered (port 9 on loopback: nothing
/// listens there).
#[test]
fn the_end_of_a_run_says_when_the_reader_never_answered() {
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "mission",
            "--perception",
            "vlm",
            "--endpoint",
            "http://127.0.0.1:9/v1",
            "--timeout-s",
            "0.2",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("note: the sign reader") && last.contains("answered 0 of"),
        "{stderr}"
    );
}

/// From a folder with no `maps/`, `bench` without `--maps` runs on the embedded hospital
/// and says so, and its rerun hints run there too and fail again (no `--map`, the mission's default);
/// with a `maps/` folder it runs on that folder's plans.
#[test]
fn bench_runs_outside_the_checkout_on_the_embedded_hospital() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let args = [
        "bench",
        "--episodes",
        "4",
        "--strategy",
        "explore",
        "--no-boards-worth",
        "--no-sign-bound",
        "--seed",
        "3",
    ];
    let out = signnav_in(dir.path(), &cache, &args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(
        stdout.lines().any(|l| l.starts_with("hospital ")),
        "{stdout}"
    );
    assert!(
        stderr.contains("benchmarking the embedded hospital"),
        "{stderr}"
    );
    for hint in stderr
        .lines()
        .filter_map(|l| l.split_once("rerun: ").map(|x| x.1))
    {
        assert!(!hint.contains("--map"), "{hint}");
        let argv: Vec<String> = shell_words(hint);
        let rerun = signnav_in(
            dir.path(),
            &cache,
            &argv.iter().map(String::as_str).collect::<Vec<_>>()[1..],
        );
        assert_eq!(
            rerun.status.code(),
            Some(1),
            "{hint}: the episode fails again"
        );
    }
    std::fs::create_dir(dir.path().join("maps")).unwrap();
    std::fs::copy(
        root().join("maps/mall.geojson"),
        dir.path().join("maps/mall.geojson"),
    )
    .unwrap();
    let out = signnav_in(dir.path(), &cache, &args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.lines().any(|l| l.starts_with("mall ")), "{stdout}");
    assert!(
        !stdout.lines().any(|l| l.starts_with("hospital ")),
        "{stdout}"
    );
}

/// A rerun hint's words (goals are quoted: `--goal "Tower A"`).
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ' ' if !quoted => {
                if !word.is_empty() {
                    words.push(std::mem::take(&mut word));
                }
            }
            _ => word.push(c),
        }
    }
    if !word.is_empty() {
        words.push(word);
    }
    words
}
