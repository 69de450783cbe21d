//! Files from outside that would block, never end or allocate without a bound: a FIFO or a
//! device where a file goes, one endless line, sizes in a config or a flag that become
//! allocations. Each is refused with exit 2 and the reason, quickly. (Issue "Hostile
//! inputs, round 3".)

mod common;

use common::{root, signnav};
use std::time::{Duration, Instant};

/// Every flag and positional that reads a file, with `{}` where the file goes.
fn file_inputs() -> Vec<Vec<&'static str>> {
    let mut inputs = vec![
        vec!["map", "check", "{}"],
        vec!["map", "places", "{}"],
        vec!["-q", "mission", "--goal", "Tower B", "--map", "{}"],
        vec!["-q", "mission", "--tree", "{}"],
        vec!["-q", "replay", "{}"],
        vec!["tree", "show", "--tree", "{}"],
        vec![
            "eval",
            "recognition",
            "--gt",
            "{}",
            "--pred",
            "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
        ],
        vec![
            "eval",
            "detection",
            "--gt",
            "fixtures/coco/gt.json",
            "--pred",
            "{}",
            "--box-format",
            "xyxy",
        ],
        vec!["bench", "--maps", "{}"],
    ];
    if cfg!(feature = "onnx") {
        inputs.extend([
            vec!["ocr", "{}"],
            vec!["-q", "read", "{}"],
            vec!["trigger", "{}"],
        ]);
    }
    if cfg!(all(feature = "onnx", feature = "vlm")) {
        inputs.extend([
            vec![
                "detect",
                "--detector",
                "onnx",
                "--onnx-config",
                "{}",
                "fixtures/real_signs/crops/umn_b_0320_0.jpg",
            ],
            vec!["vlm-replay", "--answers", "{}", "--port", "0"],
            vec!["parse", "{}", "--endpoint", "http://127.0.0.1:9/v1"],
            vec![
                "parse",
                "fixtures/real_signs/crops/umn_b_0320_0.jpg",
                "--vlm-config",
                "{}",
            ],
        ]);
    }
    inputs
}

fn with(args: &[&'static str], file: &str) -> Vec<String> {
    args.iter()
        .map(|a| {
            if *a == "{}" {
                file.to_string()
            } else {
                a.to_string()
            }
        })
        .collect()
}

/// A FIFO blocks `open` until a writer comes, and `/dev/zero` never ends: both are
/// refused as "not a regular file" by every input, in seconds.
#[test]
fn a_fifo_or_a_device_where_a_file_goes_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("plan.geojson");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo is needed here");
    // `bench --maps DIR` reads every *.geojson in DIR: a FIFO among them.
    let fifo_dir = dir.path().to_str().unwrap().to_string();
    for file in [fifo.to_str().unwrap(), "/dev/zero"] {
        for args in file_inputs() {
            let target = if args.contains(&"--maps") && file != "/dev/zero" {
                fifo_dir.as_str()
            } else {
                file
            };
            let args = with(&args, target);
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let started = Instant::now();
            let out = signnav(&refs);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
            assert!(
                stderr.contains("not a regular file") || stderr.contains("is a device"),
                "{args:?}: {stderr}"
            );
            assert!(started.elapsed() < Duration::from_secs(30), "{args:?}");
        }
    }
}

/// One endless line (no newline in 17 MiB) is refused at its bound, not read whole.
#[test]
fn a_recording_with_an_endless_line_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.jsonl");
    std::fs::write(&rec, vec![b'{'; 17 * 1024 * 1024]).unwrap();
    let out = signnav(&["-q", "replay", rec.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("longer than"), "{stderr}");
    assert!(
        stderr.len() < 1000,
        "the line is not quoted: {} bytes",
        stderr.len()
    );
}

/// Sizes that become allocations or waits, from a flag or a config file, are refused
/// naming the setting.
#[test]
fn sizes_from_flags_and_configs_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let out = signnav(&["bench", "--belief-timing", "1000000000000"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--belief-timing must be"), "{stderr}");
    if cfg!(all(feature = "onnx", feature = "vlm")) {
        let config = dir.path().join("detector.toml");
        std::fs::write(&config, "model = \"m.onnx\"\ninput_width = 4294967295\n").unwrap();
        let image = root().join("fixtures/real_signs/crops/umn_b_0320_0.jpg");
        let out = signnav(&[
            "detect",
            "--detector",
            "onnx",
            "--onnx-config",
            config.to_str().unwrap(),
            image.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("input_width must be"), "{stderr}");
        for (setting, line) in [
            ("max_retries", "max_retries = 4000000000"),
            ("max_concurrent", "max_concurrent = 100000000000"),
        ] {
            let vlm = dir.path().join("vlm.toml");
            std::fs::write(&vlm, format!("{line}\n")).unwrap();
            let out = signnav(&[
                "parse",
                image.to_str().unwrap(),
                "--vlm-config",
                vlm.to_str().unwrap(),
            ]);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{setting}: {stderr}");
            assert!(stderr.contains(setting), "{setting}: {stderr}");
        }
    }
}

/// An image is decoded by what its bytes are, not by its name: a JPEG named `.png` reads.
#[cfg(feature = "onnx")]
#[test]
fn an_image_is_decoded_by_its_content_not_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let misnamed = dir.path().join("sign.png");
    std::fs::copy(
        root().join("fixtures/real_signs/crops/umn_b_0320_0.jpg"),
        &misnamed,
    )
    .unwrap();
    let out = signnav(&["ocr", "--json", misnamed.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json["width"].as_u64().unwrap() > 0);
}

/// An answer of a million cues is scored, not searched quadratically: this took minutes
/// (a 200,000-cue answer 46 s) when each cue looked for its name among those before it;
/// the runner's 120 s bound fails the test if that comes back.
#[test]
fn an_answer_of_a_million_cues_is_scored_within_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let cues: Vec<String> = (0..1_000_000)
        .map(|i| format!("'PLACE {i}': 'left'"))
        .collect();
    let pred = serde_json::json!([{
        "frame_path": "x/IMG_0037_frame_0014_0.jpg",
        "voted response": format!("{{'S': {{}}, 'T': {{{}}}}}", cues.join(", ")),
    }]);
    let path = dir.path().join("pred.json");
    std::fs::write(&path, pred.to_string()).unwrap();
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        "fixtures/sign-understanding/gt_annotation.json",
        "--pred",
        path.to_str().unwrap(),
        "--symbol-sim",
        "charset",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("per-sign success"));
}
