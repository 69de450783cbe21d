//! Regression missions: one episode of each failure class the generated benchmark found
//! (`bench --generated`), kept in `fixtures/regressions/generated.json` with the class it
//! failed by and what changed. Each building is regenerated from its seed (generation is
//! deterministic), and the episode must now arrive (and, for a detour, reach its SPL).

use signnav::bench::{run_episodes, Episode};
use signnav::bt::default_tree;
use signnav::floorplan::generate::{generate, GenerateOptions};
use signnav::floorplan::parse_floor_plan;
use signnav::mission::Strategy;
use signnav::sim::Sensors;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(serde::Deserialize)]
struct Regression {
    /// `map generate --mixed --seed` of the building.
    building_seed: u64,
    goal: String,
    /// Route node id the robot starts at.
    start_node_id: i64,
    seed: u64,
    /// How it failed before the fix (`dead_end`, `livelock`, `time_cap`, `wrong_arrival`).
    failed_as: String,
    /// What was wrong, in words.
    why: String,
    /// Where the failure was a detour rather than a failed mission: the SPL it must reach.
    #[serde(default)]
    min_spl: Option<f64>,
}

fn regressions() -> Vec<Regression> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/regressions/generated.json");
    let text = std::fs::read_to_string(&path).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn every_failure_class_the_generated_benchmark_found_now_arrives() {
    let cases = regressions();
    assert!(cases.len() >= 3, "one episode per failure class seen");
    let tree = default_tree();
    let mut failed = Vec::new();
    for case in &cases {
        let json = generate(&GenerateOptions::mixed(case.building_seed)).unwrap();
        let plan = Arc::new(parse_floor_plan(&json.to_string(), "generated").unwrap());
        let start_node = plan.node_index(case.start_node_id).unwrap_or_else(|| {
            panic!(
                "building {}: no node {}",
                case.building_seed, case.start_node_id
            )
        });
        let episode = Episode {
            index: 0,
            seed: case.seed,
            goal: case.goal.clone(),
            start_node,
        };
        let reports = run_episodes(
            &plan,
            &tree,
            &[episode],
            Strategy::Signs,
            "noisy",
            Sensors::Noisy,
            900.0,
        )
        .unwrap();
        let report = &reports[0];
        let detour = case.min_spl.is_some_and(|min| report.spl < min);
        if !report.success || detour {
            failed.push(format!(
                "building {} goal {:?} from node {} seed {} (once {}: {}): {:?}, SPL {:.3}",
                case.building_seed,
                case.goal,
                case.start_node_id,
                case.seed,
                case.failed_as,
                case.why,
                report.stop_reason,
                report.spl
            ));
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
