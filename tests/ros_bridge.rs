//! The ROS 2 bridge over real DDS between two processes. Every run happens inside a
//! private network namespace with only loopback up (`unshare -n`), and both participants
//! are restricted to 127.0.0.1 (`--localhost-only`): no DDS traffic can leave the machine.
//! Each test uses its own domain id; every wait is bounded.
#![cfg(feature = "ros")]

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `script` with `sh` in a fresh network namespace with loopback up; `None` (with
/// the reason printed) where namespaces are not permitted.
fn in_private_network(script: &str) -> Option<std::process::Output> {
    let probe = Command::new("unshare").args(["-n", "true"]).output();
    if !probe.as_ref().is_ok_and(|o| o.status.success()) {
        eprintln!("SKIPPED: cannot create a network namespace here (unshare -n needs root)");
        return None;
    }
    let full = format!("set -e\nip link set lo up\n{script}");
    Some(
        Command::new("timeout")
            .args(["120", "unshare", "-n", "sh", "-c", &full])
            .env("SIGNNAV", env!("CARGO_BIN_EXE_signnav"))
            .env("SIGNNAV_MODELS", root().join(".cache/models"))
            .current_dir(root())
            .output()
            .unwrap(),
    )
}

fn json_lines(out: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(out)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

#[test]
fn a_640x480_rgb8_stream_at_10_hz_arrives_without_loss() {
    let Some(out) = in_private_network(
        r#"
export ROS_DOMAIN_ID=41
OUT=$(mktemp)
"$SIGNNAV" ros watch --localhost-only --reliable --frames 30 --timeout-s 60 > "$OUT" &
W=$!
"$SIGNNAV" -q sim-robot --localhost-only --reliable --frames 30 --rate-hz 10 --wait-for-subscriber-s 20
wait $W
cat "$OUT"
rm -f "$OUT"
"#,
    ) else {
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&out.stdout);
    let robot = lines
        .iter()
        .find(|v| v.get("frames_published").is_some())
        .unwrap();
    let watch = lines
        .iter()
        .find(|v| v.get("frames_received").is_some())
        .unwrap();
    assert_eq!(robot["frames_published"], 30);
    assert_eq!(watch["frames_received"], 30, "{watch}");
    assert_eq!(watch["bytes_received"], 30 * 640 * 480 * 3);
    assert_eq!(watch["encodings"], serde_json::json!(["rgb8"]));
    let rate = watch["rate_hz"].as_f64().unwrap();
    assert!(rate > 5.0 && rate < 20.0, "{rate}");
}

#[test]
fn the_trigger_runs_on_frames_that_arrive_over_dds() {
    assert!(
        root().join(".cache/models/ppocrv6-tiny/det.onnx").is_file(),
        "run `bash scripts/fetch_models.sh` (scripts/test.sh does)"
    );
    // The robot starts at the hospital's first junction facing along its first corridor.
    let Some(out) = in_private_network(
        r#"
export ROS_DOMAIN_ID=42
OUT=$(mktemp)
"$SIGNNAV" ros watch --localhost-only --reliable --frames 10 --timeout-s 60 --trigger --map maps/hospital.geojson > "$OUT" &
W=$!
"$SIGNNAV" -q sim-robot --localhost-only --reliable --frames 10 --rate-hz 5 --wait-for-subscriber-s 20 --map maps/hospital.geojson
wait $W
cat "$OUT"
rm -f "$OUT"
"#,
    ) else {
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&out.stdout);
    let watch = lines
        .iter()
        .find(|v| v.get("frames_received").is_some())
        .unwrap();
    assert_eq!(watch["frames_received"], 10, "{watch}");
    assert_eq!(watch["trigger_decisions"], 10, "{watch}");
    assert!(watch["frame_to_decision_ms_median"].as_f64().unwrap() > 0.0);
}

#[test]
fn navigate_to_pose_goals_reach_the_robot_and_cancels_stop_it() {
    let Some(out) = in_private_network(
        r#"
export ROS_DOMAIN_ID=43
OUT=$(mktemp)
"$SIGNNAV" -q sim-robot --localhost-only --duration-s 14 --rate-hz 10 > "$OUT" &
R=$!
"$SIGNNAV" -q ros goto --localhost-only --x 2 --y 0 --timeout-s 20
"$SIGNNAV" -q ros goto --localhost-only --x -3 --y 4 --cancel-after-s 0.5 --timeout-s 10
wait $R
cat "$OUT"
rm -f "$OUT"
"#,
    ) else {
        return;
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&out.stdout);
    let goals: Vec<&serde_json::Value> = lines
        .iter()
        .filter(|v| v.get("accepted").is_some())
        .collect();
    assert_eq!(goals.len(), 2, "{stdout}");
    assert_eq!(goals[0]["status_name"], "succeeded", "{}", goals[0]);
    assert!(goals[0]["feedback_messages"].as_u64().unwrap() > 0);
    assert_eq!(goals[1]["status_name"], "canceled", "{}", goals[1]);
    assert_eq!(goals[1]["canceled_by_us"], true);
    // The server saw both goals and the cancel.
    let robot = lines
        .iter()
        .find(|v| v.get("goals_received").is_some())
        .unwrap();
    assert_eq!(robot["goals_received"], 2, "{robot}");
    assert_eq!(robot["goals_succeeded"], 1, "{robot}");
    assert_eq!(robot["goals_canceled"], 1, "{robot}");
}
