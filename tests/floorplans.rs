//! Loading floor plans: the fixtures, the real NUS graph, and every rejection FORMATS.md
//! lists, each naming the feature.

use signnav::floorplan::check::summarize;
use signnav::floorplan::signage::{add_signs_to_geojson, generate_signs, SignageOptions};
use signnav::floorplan::{parse_floor_plan, FloorPlan, FloorPlanError};
use std::path::Path;

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

#[test]
fn nus_graph_has_the_published_counts() {
    let plan = FloorPlan::load(&fixture("fixtures/nus_navgraph.geojson")).unwrap();
    assert_eq!(plan.nodes.len(), 604);
    // The published 807 walkable edges and 2143 in all hold one edge from node 513 to
    // itself, which is left out with a warning.
    assert_eq!(plan.walkable_edge_count(), 806);
    assert_eq!(plan.edges.len(), 2142);
    assert!(plan
        .warnings
        .iter()
        .any(|w| w.feature_id == Some(101975) && w.message.contains("to itself")));
    assert!(plan.signs.is_empty());
    // Rooms are reached through their portals.
    let room = plan
        .places
        .iter()
        .find(|p| p.name == "COM 1")
        .expect("COM 1");
    assert!(!room.access_nodes.is_empty());
}

#[test]
fn hand_made_maps_load_clean_and_differ_in_shape() {
    let mut shapes = Vec::new();
    for name in ["hospital", "mall", "campus"] {
        let plan = FloorPlan::load(&fixture(&format!("maps/{name}.geojson"))).unwrap();
        let s = summarize(&plan);
        assert_eq!(s.cues_disagreeing, 0, "{name}: {:?}", s.warnings);
        assert!(s.unreachable_places.is_empty(), "{name}");
        assert!(s.signs >= 20 && s.places >= 10, "{name}: {s:?}");
        shapes.push((s.nodes, s.walkable_edges, s.levels.len()));
    }
    assert_eq!(shapes[2].2, 2, "the campus has two levels");
    let hospital = FloorPlan::load(&fixture("maps/hospital.geojson")).unwrap();
    assert!(hospital.find_place("Tower B").is_some());
    let real = hospital
        .signs
        .iter()
        .filter(|s| {
            s.source
                .as_ref()
                .is_some_and(|v| v["dataset"] == "sign-understanding")
        })
        .count();
    assert!(real >= 5, "hospital boards copied from the dataset: {real}");
    assert!(
        hospital.signs.iter().any(|s| s.reading.is_some()),
        "recorded readings from the released predictions"
    );
}

fn rejection(text: &str) -> String {
    match parse_floor_plan(text, "t") {
        Err(FloorPlanError::Invalid { problems }) => problems
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
        Err(other) => other.to_string(),
        Ok(_) => panic!("accepted: {text}"),
    }
}

fn collection(features: &str) -> String {
    format!(r#"{{"type": "FeatureCollection", "features": [{features}]}}"#)
}

const NODE_1: &str = r#"{"type": "Feature", "properties": {"id": 1}, "geometry": {"type": "Point", "coordinates": [0, 0]}}"#;
const NODE_2: &str = r#"{"type": "Feature", "properties": {"id": 2}, "geometry": {"type": "Point", "coordinates": [10, 0]}}"#;

#[test]
fn rejections_name_the_feature() {
    let dup = collection(&format!("{NODE_1}, {NODE_1}"));
    assert!(
        rejection(&dup).contains("feature id 1: duplicate id"),
        "{}",
        rejection(&dup)
    );

    let missing = collection(&format!(
        r#"{NODE_1}, {{"type": "Feature", "properties": {{"id": 7, "startid": 1, "endid": 99}}, "geometry": {{"type": "LineString", "coordinates": [[0,0],[1,1]]}}}}"#
    ));
    assert!(
        rejection(&missing).contains("feature id 7: edge names missing node(s) [99]"),
        "{}",
        rejection(&missing)
    );

    let no_facing = collection(
        r#"{"type": "Feature", "properties": {"id": 3, "metadata": {"kind": "sign", "cues": []}}, "geometry": {"type": "Point", "coordinates": [0, 0]}}"#,
    );
    assert!(rejection(&no_facing).contains("feature id 3: a sign needs `metadata.facing_deg`"));

    let no_cues = collection(
        r#"{"type": "Feature", "properties": {"id": 4, "metadata": {"kind": "sign", "facing_deg": 90}}, "geometry": {"type": "Point", "coordinates": [0, 0]}}"#,
    );
    assert!(rejection(&no_cues).contains("feature id 4: a sign needs `metadata.cues`"));

    let bad_dir = collection(
        r#"{"type": "Feature", "properties": {"id": 5, "metadata": {"kind": "sign", "facing_deg": 90, "cues": [{"place": "X", "label": "text", "dir": "sideways"}]}}, "geometry": {"type": "Point", "coordinates": [0, 0]}}"#,
    );
    let msg = rejection(&bad_dir);
    assert!(
        msg.contains("feature id 5") && msg.contains("unknown direction label \"sideways\""),
        "{msg}"
    );

    let huge = collection(
        r#"{"type": "Feature", "properties": {"id": 6}, "geometry": {"type": "Point", "coordinates": [1e400, 0]}}"#,
    );
    assert!(!rejection(&huge).is_empty());
    let text_coord = collection(
        r#"{"type": "Feature", "properties": {"id": 8}, "geometry": {"type": "Point", "coordinates": ["a", 0]}}"#,
    );
    assert!(rejection(&text_coord).contains("feature id 8"));

    // All problems at once, not just the first.
    let many = collection(&format!("{NODE_1}, {NODE_1}, {NODE_2}, {NODE_2}"));
    assert_eq!(rejection(&many).lines().count(), 2);
}

#[test]
fn warnings_name_unreachable_places_and_disagreeing_cues() {
    let text = collection(&format!(
        r#"{NODE_1}, {NODE_2},
        {{"type": "Feature", "properties": {{"id": 3, "metadata": {{"name": "Island"}}}}, "geometry": {{"type": "Point", "coordinates": [50, 50]}}}},
        {{"type": "Feature", "properties": {{"id": 4, "metadata": {{"name": "Shop"}}}}, "geometry": {{"type": "Point", "coordinates": [20, 0]}}}},
        {{"type": "Feature", "properties": {{"id": 10, "startid": 1, "endid": 2}}, "geometry": {{"type": "LineString", "coordinates": [[0,0],[10,0]]}}}},
        {{"type": "Feature", "properties": {{"id": 11, "startid": 2, "endid": 1}}, "geometry": {{"type": "LineString", "coordinates": [[10,0],[0,0]]}}}},
        {{"type": "Feature", "properties": {{"id": 12, "startid": 2, "endid": 4}}, "geometry": {{"type": "LineString", "coordinates": [[10,0],[20,0]]}}}},
        {{"type": "Feature", "properties": {{"id": 13, "startid": 4, "endid": 2}}, "geometry": {{"type": "LineString", "coordinates": [[20,0],[10,0]]}}}},
        {{"type": "Feature", "properties": {{"id": 20, "metadata": {{"kind": "sign", "facing_deg": 180, "cues": [{{"place": "SHOP", "label": "text", "dir": "left"}}, {{"place": "shop", "label": "text", "dir": "straight"}}]}}}}, "geometry": {{"type": "Point", "coordinates": [1, 0]}}}}"#
    ));
    let plan = parse_floor_plan(&text, "t").unwrap();
    let warnings: Vec<String> = plan
        .warnings
        .iter()
        .map(|w| format!("{:?}: {}", w.feature_id, w.message))
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("Some(3)") && w.contains("Island")),
        "{warnings:?}"
    );
    // Viewer faces east (facing 180 + 180): Shop is straight ahead, so "left" disagrees.
    assert_eq!(
        warnings
            .iter()
            .filter(|w| w.starts_with("Some(20)"))
            .count(),
        1,
        "{warnings:?}"
    );
    let s = summarize(&plan);
    assert_eq!((s.cues_agreeing, s.cues_disagreeing), (1, 1));
}

#[test]
fn generated_signage_on_the_nus_graph_agrees_with_it() {
    let path = fixture("fixtures/nus_navgraph.geojson");
    let plan = FloorPlan::load(&path).unwrap();
    let signs = generate_signs(&plan, &SignageOptions::default());
    let junctions = plan
        .route_nodes()
        .filter(|&n| plan.walkable_degree(n) >= 3)
        .count();
    assert!(
        signs.len() >= junctions,
        "{} signs for {junctions} junctions",
        signs.len()
    );
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let text = serde_json::to_string(&add_signs_to_geojson(&original, &signs)).unwrap();
    let signed = parse_floor_plan(&text, "nus").unwrap();
    assert_eq!(signed.signs.len(), signs.len());
    assert_eq!(signed.nodes.len(), 604, "existing features are kept");
    let s = summarize(&signed);
    // Boards stand by their junction; a few junctions have a twin node within centimetres.
    assert!(
        s.cues_disagreeing * 50 < s.cues,
        "{} of {} cues disagree",
        s.cues_disagreeing,
        s.cues
    );
}

/// `map generate --mixed` over a seed range never looked at while writing the generator:
/// every building loads, `map check` passes it (exit 0) and warns of nothing but the
/// names it repeats on purpose, and the same seed writes the same bytes.
#[test]
fn generated_buildings_pass_map_check() {
    use std::process::Command;
    let signnav = env!("CARGO_BIN_EXE_signnav");
    let dir = tempfile::tempdir().unwrap();
    for seed in 70_000..70_012u64 {
        let out = dir.path().join(format!("b{seed}.geojson"));
        let made = Command::new(signnav)
            .args([
                "-q",
                "map",
                "generate",
                "--mixed",
                "--seed",
                &seed.to_string(),
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        let checked = Command::new(signnav)
            .args(["map", "check", "--json"])
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(checked.status.code(), Some(0), "seed {seed}");
        let summary: serde_json::Value = serde_json::from_slice(&checked.stdout).unwrap();
        let unexpected: Vec<&serde_json::Value> = summary["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|w| {
                !w["message"]
                    .as_str()
                    .unwrap_or_default()
                    .contains("is used by")
            })
            .collect();
        assert!(unexpected.is_empty(), "seed {seed}: {unexpected:?}");
        assert_eq!(
            summary["unreachable_places"],
            serde_json::json!([]),
            "seed {seed}"
        );
        let plan = signnav::floorplan::load_floor_plan_file(&out).unwrap();
        assert!(
            plan.places.len() >= 2 && plan.route_nodes().count() >= 4,
            "seed {seed}"
        );
    }
    let again = dir.path().join("again.geojson");
    let made = Command::new(signnav)
        .args([
            "-q", "map", "generate", "--mixed", "--seed", "70003", "--out",
        ])
        .arg(&again)
        .output()
        .unwrap();
    assert!(made.status.success());
    assert_eq!(
        std::fs::read(&again).unwrap(),
        std::fs::read(dir.path().join("b70003.geojson")).unwrap()
    );
    // Bad options are refused with a reason (exit 2), not clamped.
    let bad = Command::new(signnav)
        .args(["map", "generate", "--junctions", "99999", "--out"])
        .arg(dir.path().join("bad.geojson"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("junctions"));
}

/// A plan of two named nodes and a corridor, with `meta` as node 1's metadata.
fn two_nodes_with(meta: &serde_json::Value) -> String {
    serde_json::json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"id": 1, "metadata": meta},
         "geometry": {"type": "Point", "coordinates": [0, 0]}},
        {"type": "Feature", "properties": {"id": 2, "metadata": {"name": "B"}},
         "geometry": {"type": "Point", "coordinates": [10, 0]}},
        {"type": "Feature", "properties": {"id": 3, "startid": 1, "endid": 2},
         "geometry": {"type": "LineString", "coordinates": []}},
        {"type": "Feature", "properties": {"id": 4, "startid": 2, "endid": 1},
         "geometry": {"type": "LineString", "coordinates": []}}
    ]})
    .to_string()
}

use proptest::prelude::*;

proptest! {
    /// Whatever value a metadata field holds, the plan either reads it as what it says
    /// (a whole level, a string name, a list of alias strings) or refuses it naming the
    /// field: nothing is truncated (`level: 0.5` as 0) or dropped (`name: 123`).
    #[test]
    fn metadata_is_read_as_written_or_refused(
        field in prop::sample::select(vec!["level", "name", "aliases", "category"]),
        value in proptest::prop_oneof![
            proptest::num::i64::ANY.prop_map(serde_json::Value::from),
            proptest::num::f64::NORMAL.prop_map(serde_json::Value::from),
            "[a-zA-Z ]{0,12}".prop_map(serde_json::Value::from),
            proptest::collection::vec("[a-z]{1,5}", 0..3).prop_map(serde_json::Value::from),
            proptest::bool::ANY.prop_map(serde_json::Value::from),
        ],
    ) {
        let meta = serde_json::json!({ field: value.clone() });
        match parse_floor_plan(&two_nodes_with(&meta), "t") {
            Ok(plan) => {
                let node = &plan.nodes[0];
                match field {
                    "level" => prop_assert_eq!(Some(node.level), value.as_i64()),
                    "name" => prop_assert!(value.is_string()),
                    "category" => prop_assert_eq!(node.category.as_deref(), value.as_str()),
                    _ => prop_assert!(value.as_array().is_some_and(|a| a.iter().all(|v| v.is_string()))),
                }
            }
            Err(e) => prop_assert!(e.to_string().contains(&format!("metadata.{field}")), "{}", e),
        }
    }
}
