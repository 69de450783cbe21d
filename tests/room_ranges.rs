//! Room-number ranges from board to arrival: generated boards sign the rooms down each
//! way as a range ("Rooms 007 to 012"), goals given as room numbers resolve to the room,
//! and a robot sent to a room follows the range that holds it, the board read from a
//! rendered camera frame by the offline reader (no network).

use std::path::Path;
use std::process::Command;

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(
            "SIGNNAV_MODELS",
            Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/models"),
        )
        .output()
        .unwrap()
}

/// A generated building with many rooms (seed 5151: no rule was tuned on it).
fn building(dir: &Path) -> std::path::PathBuf {
    let map = dir.join("rooms.geojson");
    let out = signnav(&[
        "-q",
        "map",
        "generate",
        "--seed",
        "5151",
        "--junctions",
        "40",
        "--places-per-junction",
        "1.5",
        // A department's name board localizes the robot before it reads a range, and
        // following a range is what this file tests.
        "--no-department-boards",
        "--out",
        map.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    map
}

/// "room 008", "Room 008" and "008" are one goal; a number no room has is refused with
/// the usual unknown-goal error, not taken for the nearest spelling.
#[test]
fn goals_given_as_room_numbers_resolve_to_the_room() {
    let dir = tempfile::tempdir().unwrap();
    let map = building(dir.path());
    let plan = signnav::floorplan::load_floor_plan_file(&map).unwrap();
    let room = plan.find_place("Room 008").unwrap().0;
    for goal in ["room 008", "Room 008", "008"] {
        assert_eq!(
            signnav::mission::resolve_goal(&plan, goal).ok(),
            Some(room),
            "{goal}"
        );
    }
    assert!(signnav::mission::resolve_goal(&plan, "room 099").is_err());
}

/// Sent to "room 008" from the far end of the building (where it starts is not told),
/// the robot reads a board off a rendered camera frame, follows the range "Rooms ... to
/// ..." that holds room 008 as the cue for its goal, and arrives at the room.
#[test]
fn a_robot_sent_to_a_room_number_follows_the_range_that_holds_it() {
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(".cache/models")
            .join(signnav::perception::ocr::DET_FILE)
            .is_file(),
        "OCR models missing: run `bash scripts/fetch_models.sh` (scripts/test.sh does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let map = building(dir.path());
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        map.to_str().unwrap(),
        "--goal",
        "room 008",
        "--strategy",
        "signs",
        "--perception",
        "rendered",
        "--parser",
        "offline",
        // The plain board style: this test is about following a range once read. With
        // the signage of the "No floor plan" issue this building's boards drew a varied
        // style the offline reader misread on every range ("Rooms 007 to U12"); how
        // well it reads the varied styles is the generated sign-reading benchmark's.
        "--boards",
        "classic",
        // Where the robot's junctions localize it before any board holds the goal's range
        // (seeds 1-6, 8 and 10 on the code of the rendered plates), it walks the shortest
        // path and follows no range; on this seed the range is read first.
        "--seed",
        "7",
        "--report",
        "-",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(report["perception"], "rendered+offline", "{report}");
    assert_eq!(report["stop_reason"], "arrived", "{}", report["events"]);
    assert_eq!(report["success"], true);
    let plan = signnav::floorplan::load_floor_plan_file(&map).unwrap();
    let goal = plan.find_place("Room 008").unwrap().0;
    let followed: Vec<&str> = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "goal_cue")
        .filter_map(|e| e["detail"].as_str())
        .filter(|d| d.ends_with("following it to the goal"))
        .collect();
    // The cue it followed to the goal is a range, and the floor plan says it holds room 008.
    let range_cue = followed.iter().find_map(|d| {
        let quoted = d.split('"').nth(1)?;
        signnav::room_range::RoomRange::parse(quoted).map(|_| quoted)
    });
    let range_cue = range_cue.unwrap_or_else(|| panic!("no range followed: {followed:?}"));
    assert!(plan.cue_names_place(range_cue, goal), "{range_cue}");
}

/// On the real NUS campus graph, where a lab is named "Makers@SoC 01-19" and its room
/// "01-19" too, each name is its own place: a goal spelt as a place is named is that
/// place, not an ambiguity between the two that hold the number.
#[test]
fn a_goal_spelt_as_a_place_is_named_is_that_place() {
    let plan = signnav::floorplan::load_floor_plan_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/nus_navgraph.geojson"),
    )
    .unwrap();
    for name in ["Makers@SoC 01-19", "01-19"] {
        let p =
            signnav::mission::resolve_goal(&plan, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(plan.places[p].name, name);
    }
}
