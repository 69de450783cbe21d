//! Nav2 Route Server graphs both ways: a real Nav2 example graph (fixtures/nav2, Apache-2.0)
//! loads in `map check` and runs missions once places are named on it, and `map import`'s
//! output keeps the rules Nav2's GeoJSON loader reads a graph by (checked by
//! tests/nav2_peer/check_route_graph.py, which restates them; no Nav2 build runs here).

mod common;

use common::{root, signnav};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const NAV2_GRAPH: &str = "fixtures/nav2/turtlebot3_graph.geojson";

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("signnav-nav2-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Nav2's rules on `file`: (nodes, edges, problems).
fn nav2_rules(file: &Path) -> (u64, u64, Vec<String>) {
    let out = Command::new("python3")
        .arg(root().join("tests/nav2_peer/check_route_graph.py"))
        .arg(file)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("checker JSON");
    let problems = v["problems"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect();
    (
        v["nodes"].as_u64().unwrap(),
        v["edges"].as_u64().unwrap(),
        problems,
    )
}

#[test]
fn a_real_nav2_graph_loads_and_runs_missions_once_places_are_named() {
    assert_eq!(nav2_rules(&root().join(NAV2_GRAPH)), (20, 65, vec![]));
    let out = signnav(&["map", "check", NAV2_GRAPH]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("nodes            20 (20 route nodes)"),
        "{text}"
    );
    assert!(text.contains("walkable edges   65"), "{text}");
    assert!(text.contains("no named place"), "{text}");
    // Places named as Nav2 carries anything else about a node: in its `metadata`.
    let mut graph: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(NAV2_GRAPH)).unwrap()).unwrap();
    let names = [
        (3, "Dock"),
        (13, "Loading Bay"),
        (19, "Office"),
        (20, "Charging Station"),
    ];
    for feature in graph["features"].as_array_mut().unwrap() {
        let id = feature["properties"]["id"].as_i64().unwrap();
        if feature["geometry"]["type"] == "Point" {
            if let Some((_, name)) = names.iter().find(|(n, _)| *n == id) {
                feature["properties"]["metadata"] = serde_json::json!({ "name": name });
            }
        }
    }
    let dir = scratch("named");
    let named = dir.join("turtlebot3_named.geojson");
    std::fs::write(&named, serde_json::to_string(&graph).unwrap()).unwrap();
    // Still a graph Nav2 reads, and now one signnav can be sent round.
    assert_eq!(nav2_rules(&named).2, Vec::<String>::new());
    for goal in ["Loading Bay", "Office", "Dock"] {
        let out = signnav(&[
            "mission",
            "--map",
            named.to_str().unwrap(),
            "--goal",
            goal,
            "--report",
            "-",
        ]);
        assert!(
            out.status.success(),
            "{goal}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(report["stop_reason"], "arrived", "{goal}: {report}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn map_import_output_keeps_nav2s_graph_rules_and_the_check_can_fail() {
    let dir = scratch("import");
    for osm in [
        "fixtures/osm/darmstadt_hbf.osm",
        "fixtures/osm/tu_dresden_apb.osm",
    ] {
        let out_file = dir.join("imported.geojson");
        let out = signnav(&["map", "import", osm, "--out", out_file.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{osm}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (nodes, edges, problems) = nav2_rules(&out_file);
        assert!(
            nodes > 50 && edges > 50,
            "{osm}: {nodes} nodes, {edges} edges"
        );
        assert_eq!(problems, Vec::<String>::new(), "{osm}");
        // Every node says its frame, as Nav2 reads it.
        let written: Value =
            serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
        for f in written["features"].as_array().unwrap() {
            if f["geometry"]["type"] == "Point" {
                assert_eq!(f["properties"]["frame"], "map", "{f}");
            }
        }
    }
    // The rules bite: an edge to no node, an id used twice, a null in metadata.
    let mut graph: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(NAV2_GRAPH)).unwrap()).unwrap();
    let features = graph["features"].as_array_mut().unwrap();
    features[20]["properties"]["endid"] = 999.into();
    features[21]["properties"]["id"] = 1.into();
    features[0]["properties"]["metadata"] = serde_json::json!({ "name": null });
    let broken = dir.join("broken.geojson");
    std::fs::write(&broken, serde_json::to_string(&graph).unwrap()).unwrap();
    let problems = nav2_rules(&broken).2.join("\n");
    assert!(problems.contains("endid 999 is no node"), "{problems}");
    assert!(
        problems.contains("id 1 is used by 2 features"),
        "{problems}"
    );
    assert!(problems.contains("node 1.name"), "{problems}");
    let _ = std::fs::remove_dir_all(&dir);
}
