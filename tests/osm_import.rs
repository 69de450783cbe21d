//! `signnav map import` on real OpenStreetMap buildings (fixtures/osm, ODbL): what the
//! importer makes of a university building and a station, the same building from XML and
//! PBF, and the whole way a user goes: import, sign, send a robot to a room by its number
//! on another floor.

use signnav::osm::{import_file, OsmError};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/osm")
        .join(name)
}

#[test]
fn the_university_building_imports_with_its_rooms_reachable_across_its_floors() {
    let imported = import_file(&fixture("tu_dresden_apb.osm"), &mut |_| {}).expect("imports");
    let report = &imported.report;
    assert_eq!(report.levels, [0, 1, 2, 3], "{report}");
    assert!(report.rooms >= 350, "{report}");
    assert!(report.lifts >= 2 && report.staircases >= 3, "{report}");
    let share = report
        .named_rooms_reachable
        .expect("a main entrance is mapped");
    assert!(share >= 0.9, "{share}: {report}");
    // Rooms go by their number, with "Room N" as an alias.
    let plan = &imported.plan;
    let (room, _) = plan.find_place("room 3078").expect("room 3078 resolves");
    assert_eq!(plan.places[room].name, "3078");
    assert_eq!(plan.nodes[plan.places[room].node].level, 3);
    // Floors are joined: a path from the main entrance to a third-floor room exists.
    let entrance = plan.find_place("Main Entrance").expect("main entrance").0;
    let dist = plan.distances_to(&plan.places[entrance].access_nodes);
    assert!(plan.places[room]
        .access_nodes
        .iter()
        .any(|&n| dist[n].is_finite()));
    // What the file says of itself comes through: metres around an origin, the licence.
    assert_eq!(imported.geojson["crs"]["type"], "local_enu");
    assert!(imported.geojson["licence"]
        .as_str()
        .unwrap_or_default()
        .contains("ODbL"));
}

#[test]
fn xml_and_pbf_of_one_building_give_the_same_plan() {
    let xml = import_file(&fixture("tu_dresden_apb.osm"), &mut |_| {}).expect("xml");
    let pbf = import_file(&fixture("tu_dresden_apb.osm.pbf"), &mut |_| {}).expect("pbf");
    assert_eq!(xml.report.levels, pbf.report.levels);
    assert_eq!(xml.report.rooms, pbf.report.rooms);
    assert_eq!(xml.report.places, pbf.report.places);
    let (a, b) = (xml.report.route_nodes as f64, pbf.report.route_nodes as f64);
    assert!((a - b).abs() <= 0.02 * a, "{a} vs {b} route nodes");
}

#[test]
fn the_station_has_its_platforms_below_the_hall_and_lifts_between() {
    let imported = import_file(&fixture("darmstadt_hbf.osm"), &mut |_| {}).expect("imports");
    let report = &imported.report;
    assert!(
        report.levels.contains(&-1) && report.levels.contains(&0),
        "{report}"
    );
    assert!(report.lifts >= 4, "{report}");
    let plan = &imported.plan;
    let platforms: Vec<_> = plan
        .places
        .iter()
        .filter(|p| p.category.as_deref() == Some("platform"))
        .collect();
    assert!(platforms.len() >= 4, "{:?}", plan.place_names());
    assert!(platforms.iter().all(|p| plan.nodes[p.node].level == -1));
    // "Platform 5" names the platform of tracks 5 and 6.
    let (p, _) = plan.find_place("Platform 5").expect("platform 5");
    assert!(
        plan.places[p].name.contains("5+6"),
        "{}",
        plan.places[p].name
    );
}

#[test]
fn what_is_not_osm_is_refused_with_why() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases: [(&str, &[u8]); 4] = [
        (
            "plan.geojson",
            br#"{"type":"FeatureCollection","features":[]}"#,
        ),
        ("page.osm", b"<html><body>not a map</body></html>"),
        ("empty.osm", b""),
        (
            "noise.osm.pbf",
            &[0x13, 0x37, 0xff, 0x00, 0x42, 0x42, 0x42, 0x42, 0x42],
        ),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).expect("write");
        let err = import_file(&path, &mut |_| {}).err();
        assert!(
            matches!(err, Some(OsmError::NotOsm(_) | OsmError::Malformed(_))),
            "{name}: {err:?}"
        );
    }
    // OSM with nothing walkable in it: refused, not an empty plan.
    let path = dir.path().join("roads.osm");
    std::fs::write(
        &path,
        "<osm><node id='1' lat='51' lon='13'/><node id='2' lat='51.001' lon='13'/>\
         <way id='3'><nd ref='1'/><nd ref='2'/><tag k='highway' v='primary'/></way></osm>",
    )
    .expect("write");
    assert!(matches!(
        import_file(&path, &mut |_| {}),
        Err(OsmError::NothingWalkable(_))
    ));
}

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .output()
        .expect("signnav runs")
}

fn text(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

#[test]
fn from_an_osm_file_to_a_robot_at_a_room_on_another_floor() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plan = dir.path().join("apb.geojson");
    let signed = dir.path().join("apb_signed.geojson");
    let report = dir.path().join("report.json");
    let picture = dir.path().join("mission.svg");
    let osm = fixture("tu_dresden_apb.osm");
    let out = signnav(&["map", "import", text(&osm), "--out", text(&plan), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let import: serde_json::Value = serde_json::from_slice(&out.stdout).expect("report JSON");
    assert!(
        import["named_rooms_reachable"].as_f64().unwrap_or(0.0) >= 0.9,
        "{import}"
    );
    let out = signnav(&["map", "signage", text(&plan), "--out", text(&signed)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // From the main entrance (ground floor) to room 2086 on the second floor, by its
    // number, reading the boards on the way, noisy sensors (the defaults).
    let out = signnav(&[
        "mission",
        "--map",
        text(&signed),
        "--goal",
        "room 2086",
        "--start",
        "114",
        "--seed",
        "1",
        "--strategy",
        "signs",
        "--report",
        text(&report),
        "--render",
        text(&picture),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    assert_eq!(report["success"], true, "{stderr}\n{report}");
    assert!(report["signs_read"].as_u64().unwrap_or(0) >= 1, "{report}");
    let events = report["events"].to_string();
    assert!(
        events.contains("lift/stairs"),
        "no ride between floors: {events}"
    );
    // The mission picture draws the imported building, a panel per floor it crossed.
    let svg = std::fs::read_to_string(&picture).expect("mission picture");
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(200)]);
    for floor in ["level 0", "level 2"] {
        assert!(svg.contains(floor), "no {floor:?} panel in the picture");
    }
    // Random starts and goals across the floors (rooms by number, facilities with no
    // plate, rooms whose plate is missing): `signs` and `oracle` arrive in at least 90 %
    // (100 % of 40 each when this was written; 0.74 and 0.87 of 100 while the belief's
    // motion update spread over doors 2 m apart).
    let bench = dir.path().join("bench.json");
    let out = signnav(&[
        "bench",
        "--maps",
        text(&signed),
        "--episodes",
        "40",
        "--seed",
        "0",
        "--strategy",
        "signs",
        "--strategy",
        "oracle",
        "--no-boards-worth",
        "--no-sign-bound",
        "--out",
        text(&bench),
        "-q",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bench: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&bench).expect("bench")).expect("JSON");
    let summaries = bench["summaries"].as_array().expect("summaries");
    assert_eq!(summaries.len(), 2, "{bench}");
    for summary in summaries {
        let success = summary["success_rate"].as_f64().unwrap_or(0.0);
        assert!(success >= 0.9, "{summary}");
    }
    // Garbage is refused with exit 2, not imported.
    let junk = dir.path().join("junk.osm");
    std::fs::write(&junk, "<html/>").expect("write");
    let out = signnav(&["map", "import", text(&junk), "--out", text(&plan)]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The hand-written plans a new user gets wrong: each gets its line from `map check`.
#[test]
fn map_check_names_the_likely_mistakes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let node = |id: i64, x: f64, y: f64, meta: serde_json::Value| {
        serde_json::json!({"type": "Feature", "properties": {"id": id, "metadata": meta},
            "geometry": {"type": "Point", "coordinates": [x, y]}})
    };
    let edge = |id: i64, a: i64, b: i64, p: [f64; 2], q: [f64; 2]| {
        serde_json::json!({"type": "Feature", "properties": {"id": id, "startid": a, "endid": b},
            "geometry": {"type": "LineString", "coordinates": [p, q]}})
    };
    let both = |id: i64, a: i64, b: i64, p: [f64; 2], q: [f64; 2]| {
        [edge(id, a, b, p, q), edge(id + 1, b, a, q, p)]
    };
    let plan = |features: Vec<serde_json::Value>| serde_json::json!({"type": "FeatureCollection", "features": features});
    let mut wrong_key = node(2, 10.0, 0.0, serde_json::json!({}));
    wrong_key["properties"]["name"] = "Room 101".into();
    let (a, b, c) = ([13.7221, 51.025], [13.7222, 51.025], [13.7223, 51.0251]);
    let cases = [
        (
            "wrong_key",
            plan(
                [
                    vec![node(1, 0.0, 0.0, serde_json::json!({})), wrong_key],
                    both(10, 1, 2, [0.0, 0.0], [10.0, 0.0]).to_vec(),
                ]
                .concat(),
            ),
            "`properties.name` is not read",
        ),
        (
            "degrees",
            plan(
                [
                    vec![
                        node(1, a[0], a[1], serde_json::json!({})),
                        node(2, b[0], b[1], serde_json::json!({"name": "Lab"})),
                        node(3, c[0], c[1], serde_json::json!({})),
                    ],
                    both(10, 1, 2, a, b).to_vec(),
                    both(12, 2, 3, b, c).to_vec(),
                ]
                .concat(),
            ),
            "look like longitude/latitude degrees",
        ),
        (
            "one_way",
            plan(
                [
                    vec![
                        node(1, 0.0, 0.0, serde_json::json!({})),
                        node(2, 10.0, 0.0, serde_json::json!({})),
                        node(3, 20.0, 0.0, serde_json::json!({"name": "Lab"})),
                    ],
                    both(10, 1, 2, [0.0, 0.0], [10.0, 0.0]).to_vec(),
                    vec![edge(12, 2, 3, [10.0, 0.0], [20.0, 0.0])],
                ]
                .concat(),
            ),
            "can be reached but not left",
        ),
    ];
    for (name, json, expected) in cases {
        let path = dir.path().join(format!("{name}.geojson"));
        std::fs::write(&path, json.to_string()).expect("write");
        let out = signnav(&["map", "check", "--json", text(&path)]);
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("summary");
        assert!(
            summary["warnings"].to_string().contains(expected),
            "{name}: {summary}"
        );
    }
    let path = dir.path().join("no_edges.geojson");
    std::fs::write(
        &path,
        plan(vec![node(1, 0.0, 0.0, serde_json::json!({"name": "Lab"}))]).to_string(),
    )
    .expect("write");
    assert_eq!(
        signnav(&["map", "check", text(&path)]).status.code(),
        Some(2)
    );
}
