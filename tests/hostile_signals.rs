//! Signals at any moment of a run: a mission stops at its next tick and writes its partial
//! report, also when the signal came while its map was loading; a bench keeps the episodes
//! it finished; a command that cannot stop cleanly ends at once. (Issue "Hostile inputs,
//! round 3".)

mod common;

use common::root;
use std::process::Command;
use std::time::{Duration, Instant};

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

/// Sends `signal` to a running child and waits (bounded) for it to end.
fn signal_and_wait(child: &mut std::process::Child, signal: i32) -> std::process::ExitStatus {
    // SAFETY: kill(2) on the child's pid; no memory is shared.
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
    let sent = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(sent.elapsed() < Duration::from_secs(60), "did not stop");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// SIGTERM or SIGHUP while a big map loads (before the mission's first tick): the mission
/// still stops at its first tick and writes its report; before, the signal killed it with
/// nothing written.
#[test]
fn a_signal_while_the_map_loads_still_leaves_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.geojson");
    let generated = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["-q", "map", "generate", "--junctions", "1500", "--out"])
        .arg(&big)
        .current_dir(root())
        .status()
        .unwrap();
    assert!(generated.success());
    for signal in [libc::SIGTERM, libc::SIGHUP] {
        let report = dir.path().join(format!("report_{signal}.json"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_signnav"))
            .args(["-q", "mission", "--goal", "Toilets", "--map"])
            .arg(&big)
            .arg("--report")
            .arg(&report)
            .current_dir(root())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Loading this plan takes about a second; the mission itself much longer.
        std::thread::sleep(Duration::from_millis(300));
        let status = signal_and_wait(&mut child, signal);
        assert_eq!(status.code(), Some(1), "signal {signal}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        assert_eq!(report["stop_reason"], "interrupted", "{report}");
    }
}

/// SIGTERM to a bench: it ends after the episodes under way, prints their rows and writes
/// them to `--out` (exit 1, saying it was stopped); before, everything was lost.
#[test]
fn a_stopped_bench_keeps_the_episodes_it_finished() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["bench", "--maps", "maps", "--episodes", "2000", "--out"])
        .arg(&out)
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(3));
    let status = signal_and_wait(&mut child, libc::SIGTERM);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("stopped by a signal"), "{stderr}");
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.lines().count() >= 2, "no row: {table}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let episodes: u64 = written["summaries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["episodes"].as_u64().unwrap())
        .sum();
    assert!(episodes > 0 && episodes < 2000 * 4 * 3, "{episodes}");
}

/// A command that cannot stop cleanly ends at once on a signal, as without a handler
/// (the handler must not make `map generate` unkillable).
#[test]
fn a_command_that_cannot_stop_cleanly_ends_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["-q", "map", "generate", "--junctions", "5000", "--out"])
        .arg(dir.path().join("g.geojson"))
        .current_dir(root())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let sent = Instant::now();
    let status = signal_and_wait(&mut child, libc::SIGTERM);
    assert_eq!(status.code(), Some(128 + libc::SIGTERM));
    assert!(sent.elapsed() < Duration::from_secs(2));
}
