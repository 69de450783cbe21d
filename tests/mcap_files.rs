//! `--mcap` files read by an independent reader: the Python `mcap` package with
//! `mcap-ros2-support` decoding every message from the schemas the file carries (as
//! Foxglove does), and where the ROS 2 Python wheels are installed, `rclpy.serialization`
//! decoding the same bytes (tests/mcap_peer/read_mcap.py). The reader comes from
//! scripts/fetch_mcap_reader.sh (run by scripts/test.sh); without it these tests fail with
//! the reason, unless SIGNNAV_ALLOW_SKIP=1 says to skip them.

mod common;

use common::{root, signnav};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The reader's Python, or `None` (with the reason printed) where skipping is allowed.
fn reader() -> Option<PathBuf> {
    let python = root().join(".cache/venv-mcap/bin/python");
    let ok = Command::new(&python)
        .args(["-c", "import mcap.reader, mcap_ros2.decoder"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(python);
    }
    let why =
        std::fs::read_to_string(root().join(".cache/venv-mcap.unavailable")).unwrap_or_else(|_| {
            "run `bash scripts/fetch_mcap_reader.sh` (scripts/test.sh does)".into()
        });
    if std::env::var("SIGNNAV_ALLOW_SKIP").is_ok_and(|v| v == "1") {
        eprintln!("SKIPPED (SIGNNAV_ALLOW_SKIP=1): the MCAP reader is not installed: {why}");
        return None;
    }
    panic!("the MCAP reader is not installed: {why}");
}

/// Whether rclpy and the message packages are there to cross-check the bytes.
fn rclpy_args() -> Vec<String> {
    let python = root().join(".cache/venv-ros/bin/python");
    let ok = Command::new(&python)
        .args(["-c", "import rclpy, nav_msgs.msg, visualization_msgs.msg"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        vec!["--rclpy".into()]
    } else {
        eprintln!(
            "note: rclpy is not installed, the MCAP bytes are decoded by mcap-ros2-support only"
        );
        Vec::new()
    }
}

/// Runs the reader on `file`; with rclpy's packages the rclpy venv runs it (it has both).
fn read(file: &Path, extra: &[&str]) -> Value {
    let mcap_python = reader().expect("checked by the caller");
    let rclpy = rclpy_args();
    // rclpy's venv has its own Python; the mcap packages are put on its path.
    let (python, path) = if rclpy.is_empty() || extra.contains(&"--stream") {
        (mcap_python, String::new())
    } else {
        let site = Command::new(&mcap_python)
            .args([
                "-c",
                "import mcap, os; print(os.path.dirname(os.path.dirname(mcap.__file__)))",
            ])
            .output()
            .expect("find the mcap package");
        (
            root().join(".cache/venv-ros/bin/python"),
            String::from_utf8_lossy(&site.stdout).trim().to_string(),
        )
    };
    let mut cmd = Command::new(python);
    cmd.arg(root().join("tests/mcap_peer/read_mcap.py"))
        .arg(file)
        .args(extra);
    if !path.is_empty() {
        cmd.env("PYTHONPATH", path).args(&rclpy);
    }
    let out = cmd.output().expect("run the MCAP reader");
    assert!(
        out.status.success(),
        "the reader failed on {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the reader's JSON")
}

fn count(summary: &Value, topic: &str) -> u64 {
    summary["topics"][topic]["count"].as_u64().unwrap_or(0)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signnav-mcap-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// A seeded mission on the hospital with a laser, written as a report, a recording and an
/// MCAP file.
fn mission(dir: &Path, extra: &[&str]) -> (Value, PathBuf) {
    let (mcap, report, record) = (
        dir.join("run.mcap"),
        dir.join("report.json"),
        dir.join("run.jsonl"),
    );
    let mut args = vec![
        "mission",
        "--map",
        "maps/hospital.geojson",
        "--goal",
        "Tower B",
        "--seed",
        "3",
        "--sensors",
        "laser",
        "--mcap",
        mcap.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--record",
        record.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = signnav(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    (report, mcap)
}

#[test]
fn a_missions_mcap_decodes_channel_by_channel_in_an_independent_reader() {
    if reader().is_none() {
        return;
    }
    let dir = scratch("mission");
    let (report, mcap) = mission(&dir, &[]);
    let s = read(&mcap, &[]);
    assert_eq!(s["profile"], "ros2");
    // What the run is, as metadata, and the tree it ran, for Groot and for signnav.
    let meta = &s["metadata"]["signnav"];
    assert_eq!(meta["goal"], "Tower B");
    assert_eq!(meta["map"], "hospital");
    assert_eq!(meta["seed"], "3");
    assert_eq!(meta["source"], "sim");
    let xml = s["attachments"]["tree.xml"]["data"].as_str().unwrap();
    let tree_file = dir.join("tree.xml");
    std::fs::write(&tree_file, xml).unwrap();
    let shown = signnav(&[
        "tree",
        "show",
        "--tree",
        tree_file.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(
        shown.status.success(),
        "{}",
        String::from_utf8_lossy(&shown.stderr)
    );
    let default_tree = signnav(&["tree", "show", "--format", "json"]);
    assert_eq!(shown.stdout, default_tree.stdout);
    assert_eq!(
        s["attachments"]["tree.json"]["media_type"],
        "application/json"
    );
    // Every channel declared with its ROS 2 type, and every message decoded.
    let expected = [
        ("/tf", "tf2_msgs/TFMessage"),
        ("/odom", "nav_msgs/Odometry"),
        ("/scan", "sensor_msgs/LaserScan"),
        ("/signnav/ground_truth", "geometry_msgs/PoseStamped"),
        ("/signnav/belief", "geometry_msgs/PoseStamped"),
        ("/signnav/belief_mass", "visualization_msgs/MarkerArray"),
        ("/signnav/goal", "geometry_msgs/PoseStamped"),
        ("/signnav/floor_plan", "visualization_msgs/MarkerArray"),
        ("/signnav/boards", "visualization_msgs/MarkerArray"),
        ("/signnav/topo_map", "visualization_msgs/MarkerArray"),
        ("/signnav/events", "std_msgs/String"),
        ("/signnav/tree", "std_msgs/String"),
        ("/signnav/report", "std_msgs/String"),
    ];
    for (topic, ty) in expected {
        assert_eq!(s["channels"][topic], ty, "{topic}");
        assert!(count(&s, topic) > 0, "no message on {topic}: {s}");
    }
    // A robot's own camera and sensor frames: declared, empty in simulation.
    assert_eq!(s["channels"]["/camera/image_raw"], "sensor_msgs/Image");
    assert_eq!(s["channels"]["/tf_static"], "tf2_msgs/TFMessage");
    assert_eq!(
        s["channels"]["/camera/depth/image_raw"],
        "sensor_msgs/Image"
    );
    let camera = count(&s, "/camera/image_raw") + count(&s, "/camera/depth/image_raw");
    assert_eq!(camera + count(&s, "/tf_static"), 0);
    let decoded: u64 = expected.iter().map(|(t, _)| count(&s, t)).sum();
    assert_eq!(Some(decoded), s["statistics_messages"].as_u64());
    // The drivers' streams at 10 Hz for the whole run: one per tick.
    let ticks = (report["sim_time_s"].as_f64().unwrap() / 0.1).round() as u64;
    for topic in ["/odom", "/tf", "/scan", "/signnav/ground_truth"] {
        let n = count(&s, topic);
        assert!(
            n.abs_diff(ticks) <= 2,
            "{topic}: {n} messages for {ticks} ticks"
        );
    }
    assert_eq!(
        s["tf_frames"],
        serde_json::json!(["map->odom", "odom->base_link"])
    );
    assert_eq!(s["scan_ranges"], serde_json::json!([360]));
    assert_eq!(s["goal_frames"], serde_json::json!(["odom"]));
    // One board message per board read, the last holding every board read with its text.
    let boards_read = report["signs_read"].as_u64().unwrap();
    assert!(boards_read > 0, "the seed reads no board: {report}");
    let texts = s["boards_text"].as_array().unwrap();
    assert_eq!(texts.len() as u64, boards_read, "{texts:?}");
    assert!(texts
        .iter()
        .all(|t| t.as_str().unwrap().starts_with("board ")));
    // The floor plan: its 15 places and 36 boards, each board with what it says.
    let plan = &s["floor_plan_namespaces"];
    assert_eq!(plan["places"], 15);
    assert_eq!(plan["plan_boards"], 36);
    assert_eq!(plan["plan_board_text"], 36);
    assert_eq!(plan["corridors"], 1);
    assert!(s["topo_map_namespaces"]["topo_junctions"] == 1);
    // The belief's mass drawn at each update, as often as its best pose.
    assert_eq!(
        count(&s, "/signnav/belief_mass"),
        count(&s, "/signnav/belief")
    );
    // The report on the file is the report the mission wrote; events from start to end.
    assert_eq!(s["report"], report);
    let events = s["events"].as_array().unwrap();
    assert_eq!(events.first().unwrap(), "start");
    assert_eq!(events.last().unwrap(), "arrived");
    // Where rclpy is installed, it decoded the same bytes to the same values.
    if s["rclpy_types"].as_array().is_some_and(|t| !t.is_empty()) {
        assert!(s["rclpy_checked"].as_u64().unwrap() > 1000, "{s}");
        assert_eq!(s["rclpy_disagreed"], serde_json::json!([]));
    }
    // A replay of the recording writes the same boards, report and markers.
    let replayed = dir.join("replay.mcap");
    let out = signnav(&[
        "replay",
        dir.join("run.jsonl").to_str().unwrap(),
        "--map",
        "maps/hospital.geojson",
        "--mcap",
        replayed.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = read(&replayed, &[]);
    assert_eq!(r["report"], report);
    assert_eq!(r["boards_text"], s["boards_text"]);
    assert_eq!(r["floor_plan_namespaces"], s["floor_plan_namespaces"]);
    // A replay has the truth at every tick (for the scan) but odometry only where the
    // mission asked for it.
    assert_eq!(count(&r, "/scan"), count(&s, "/scan"));
    assert!(count(&r, "/odom") < count(&s, "/odom") / 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_cut_short_reads_up_to_its_cut_and_scans_can_be_thinned() {
    if reader().is_none() {
        return;
    }
    let dir = scratch("cut");
    let (_, mcap) = mission(&dir, &["--mcap-scan-every", "10"]);
    let whole = read(&mcap, &[]);
    let scans = count(&whole, "/scan");
    let ticks = count(&whole, "/odom");
    assert!(
        scans.abs_diff(ticks / 10) <= 1,
        "{scans} scans for {ticks} ticks"
    );
    // A killed run leaves the bytes written so far: chunks are closed every 10 s of the
    // run, so a file cut in half still holds about half its messages.
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let part = read(&cut, &["--stream"]);
    let total = whole["statistics_messages"].as_u64().unwrap();
    let got = part["messages"].as_u64().unwrap();
    assert!(
        !part["stopped_by"].is_null(),
        "the cut went unnoticed: {part}"
    );
    assert!(
        got * 4 > total && got < total,
        "{got} of {total} messages before the cut"
    );
    assert!(part["topics"]["/signnav/floor_plan"] == 1, "{part}");
    // No scan at all when asked for none.
    let none = scratch("none");
    let (_, mcap) = mission(&none, &["--mcap-scan-every", "0"]);
    assert_eq!(count(&read(&mcap, &[]), "/scan"), 0);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&none);
}

#[test]
fn an_mcap_path_that_cannot_be_written_is_refused_before_the_run() {
    let out = signnav(&[
        "mission",
        "--map",
        "maps/hospital.geojson",
        "--goal",
        "Tower B",
        "--mcap",
        "/nonexistent-dir/run.mcap",
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--mcap"), "{err}");
    assert!(!err.contains("arrived"), "the run started: {err}");
}

#[test]
fn a_rendered_missions_camera_frames_are_in_its_mcap() {
    if reader().is_none() {
        return;
    }
    let dir = scratch("rendered");
    let (mcap, report) = (dir.join("run.mcap"), dir.join("report.json"));
    let out = signnav(&[
        "mission",
        "--map",
        "maps/hospital.geojson",
        "--goal",
        "Tower B",
        "--perception",
        "rendered",
        "--parser",
        "noisy",
        "--max-time-s",
        "30",
        "--mcap",
        mcap.to_str().unwrap(),
        "--mcap-images-every",
        "2",
        "--report",
        report.to_str().unwrap(),
    ]);
    // 30 s is too short to arrive: the run is here for its frames.
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let s = read(&mcap, &[]);
    // Every second frame the camera rendered while driving (the crops' own renders are not
    // camera frames), decoded as 640x480 rgb8 images.
    let rendered = &report["rendered"];
    let frames = rendered["frames"].as_u64().unwrap() - rendered["crops"].as_u64().unwrap();
    assert!(frames >= 20, "{report}");
    assert_eq!(count(&s, "/camera/image_raw"), frames.div_ceil(2), "{s}");
    assert_eq!(s["image_sizes"], serde_json::json!([[640, 480, "rgb8"]]));
    // With the depth the camera rendered, in metres (32FC1), frame for frame.
    assert_eq!(
        count(&s, "/camera/depth/image_raw"),
        frames.div_ceil(2),
        "{s}"
    );
    assert_eq!(s["depth_sizes"], serde_json::json!([[640, 480, "32FC1"]]));
    let _ = std::fs::remove_dir_all(&dir);
}
