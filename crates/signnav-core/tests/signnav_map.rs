//! The lean `signnav-map` binary on the repository's floor plans and on bad files.

use std::path::PathBuf;
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn signnav_map(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav-map"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

#[test]
fn it_lists_the_places_and_checks_a_good_plan() {
    let out = signnav_map(&["places", "maps/mall.geojson", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let places: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(places.len() >= 5, "{places:?}");
    assert!(places
        .iter()
        .any(|p| p["name"] == "Cinema" && p["reachable"] == true));
    let text = signnav_map(&["places", "maps/mall.geojson"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("Cinema"));
    let check = signnav_map(&["check", "maps/campus.geojson", "--json"]);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert!(summary.is_object(), "{summary}");
}

#[test]
fn a_missing_or_broken_plan_exits_2_with_the_reason() {
    let out = signnav_map(&["check", "maps/hospitl.geojson"]);
    assert_eq!(out.status.code(), Some(2));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("did you mean maps/hospital.geojson?"),
        "{said}"
    );
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.geojson");
    std::fs::write(
        &broken,
        r#"{"type":"FeatureCollection","features":[{"type":"Feature"}]}"#,
    )
    .unwrap();
    let out = signnav_map(&["check", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("rejected"));
}
