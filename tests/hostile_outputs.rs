//! Where a run's outputs go when that place is hostile: a full or closed stdout, an output
//! path that is also an input, a path found bad only after the work. Every such run ends
//! with a one-line error and a nonzero exit, never a panic, never a lost or overwritten
//! file. (Issue "Hostile inputs, round 3".)

mod common;

use common::{signnav_to, Stdout};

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
