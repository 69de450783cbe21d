//! Following boards with no floor plan, on generated buildings, with perfect reading (the
//! `sign-bound` setting): what the robot does where a chain of boards meets what the
//! world is like. A goal's door on a corridor's own line (two ways leave the junction at
//! one bearing, one of them the door's) is passed by, its plate read on the way; the
//! robot goes back for it along the look-alike way instead of shuttling between the
//! boards on either side of the door until its time runs out.

mod common;

use common::signnav;
use std::path::Path;

fn text(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs a mapless mission with perfect reading on a `map generate --mixed` building and
/// returns its report.
fn mission(
    dir: &Path,
    building_seed: &str,
    goal: &str,
    start: &str,
    seed: &str,
) -> serde_json::Value {
    let map = dir.join(format!("b{building_seed}.geojson"));
    let out = signnav(&[
        "-q",
        "map",
        "generate",
        "--mixed",
        // The door plates are what this file tests: a department's name board over its
        // door would arrive before the plate is passed.
        "--no-department-boards",
        "--seed",
        building_seed,
        "--out",
        text(&map),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = dir.join(format!("r{building_seed}.json"));
    let out = signnav(&[
        "mission",
        "--map",
        text(&map),
        "--goal",
        goal,
        "--start",
        start,
        "--seed",
        seed,
        "--strategy",
        "mapless",
        "--sensors",
        "ideal",
        "--perception",
        "oracle",
        "--report",
        text(&report),
        "--quiet",
    ]);
    assert!(
        out.status.code().is_some(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON")
}

/// The Florist's door stands on the line of the corridor from the board that names it:
/// the robot drives past it to the next junction, reads the plate on the way, finds no
/// plate there, and goes back for it along the look-alike way (before, it walked between
/// the two boards for the whole 900 s).
#[test]
fn a_goal_plate_passed_on_the_way_is_gone_back_for_on_the_look_alike_way() {
    let dir = tempfile::tempdir().expect("tempdir");
    let report = mission(dir.path(), "700090", "Florist", "3", "700092100271");
    let events = report["events"].to_string();
    assert_eq!(report["success"], true, "{events}");
    assert!(
        events.contains("back to the goal's plate, passed on the way")
            && events.contains("the look-alike way beside the one that passed the goal's plate"),
        "{events}"
    );
    assert!(report["spl"].as_f64().unwrap_or(0.0) >= 0.3, "{report}");
}
