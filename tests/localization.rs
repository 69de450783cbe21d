//! The floor-plan belief and the strategies built on it: property tests of the filter,
//! missions with every strategy on every map, and the benchmark at small N.

use proptest::prelude::*;
use signnav::bench::{correct_after_two_signs, run_episodes, sample_episodes, summarize};
use signnav::bt::default_tree;
use signnav::cue::Cue;
use signnav::floorplan::{parse_floor_plan, FloorPlan, DEFAULT_MAP_GEOJSON};
use signnav::geometry::wrap_deg;
use signnav::mission::Strategy;
use signnav::topomap::belief::{Belief, SeenOpening, YAW_BINS};
use std::path::PathBuf;
use std::sync::Arc;

fn hospital() -> Arc<FloorPlan> {
    Arc::new(parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").unwrap())
}

/// Rotates a map-frame vector into an odometry frame turned by `yaw_deg`.
fn to_odom(v: [f64; 2], yaw_deg: f64) -> [f64; 2] {
    let r = (-yaw_deg).to_radians();
    [
        v[0] * r.cos() - v[1] * r.sin(),
        v[0] * r.sin() + v[1] * r.cos(),
    ]
}

fn openings_at(plan: &FloorPlan, node: usize, yaw_deg: f64) -> Vec<SeenOpening> {
    plan.outgoing_walkable(node)
        .into_iter()
        .map(|e| SeenOpening {
            bearing_deg: plan.edge_bearing_deg(e).map(|b| wrap_deg(b - yaw_deg)),
            level_change: plan.nodes[plan.edge_end(e)].level - plan.nodes[node].level,
        })
        .collect()
}

fn exact_signs_at(plan: &FloorPlan, node: usize, yaw_deg: f64) -> Vec<Vec<(Cue, Vec<f64>)>> {
    plan.signs
        .iter()
        .filter(|s| plan.sign_anchor_node(s) == Some(node))
        .map(|s| {
            s.cues
                .iter()
                .map(|c| (c.clone(), c.dir.world_bearings_deg(s.facing_deg - yaw_deg)))
                .collect()
        })
        .collect()
}

fn node_mass(belief: &Belief, node: usize) -> f64 {
    (0..YAW_BINS)
        .map(|b| belief.probability_of(node, b as f64 * 360.0 / YAW_BINS as f64))
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// With exact readings on consistent signage, the true node is never ruled out, and
    /// the belief stays a normalised distribution after every update.
    #[test]
    fn exact_evidence_never_rules_out_the_truth(start in 0usize..22, yaw in -180.0f64..180.0, walk in prop::collection::vec(0usize..4, 1..12)) {
        let plan = hospital();
        let mut node = start % plan.nodes.len();
        let mut belief = Belief::uniform(Arc::clone(&plan));
        let check = |belief: &Belief, node: usize| -> Result<(), TestCaseError> {
            prop_assert!((belief.total() - 1.0).abs() < 1e-9, "total {}", belief.total());
            let best = plan.route_nodes().map(|n| node_mass(belief, n)).fold(0.0, f64::max);
            prop_assert!(node_mass(belief, node) >= 0.01 * best, "true node {} mass {} vs best {}", plan.nodes[node].id, node_mass(belief, node), best);
            Ok(())
        };
        belief.openings_update(&openings_at(&plan, node, yaw));
        check(&belief, node)?;
        for step in walk {
            let out = plan.outgoing_walkable(node);
            let e = out[step % out.len()];
            let next = plan.edge_end(e);
            let (a, b) = (&plan.nodes[node], &plan.nodes[next]);
            belief.motion_update(to_odom([b.x_m - a.x_m, b.y_m - a.y_m], yaw), b.level - a.level);
            node = next;
            belief.openings_update(&openings_at(&plan, node, yaw));
            check(&belief, node)?;
            for cues in exact_signs_at(&plan, node, yaw) {
                belief.sign_update(&cues);
                check(&belief, node)?;
            }
        }
    }

    /// Any sequence of readings and moves, however wrong, keeps the belief normalised.
    #[test]
    fn any_evidence_keeps_a_distribution(moves in prop::collection::vec((-60.0f64..60.0, -60.0f64..60.0), 0..6),
                                         bearings in prop::collection::vec(-400.0f64..400.0, 0..6),
                                         names in prop::collection::vec(prop::sample::select(vec!["TOWER B", "TOWER A", "EMERGENCY", "XYZ", "", "TOILET"]), 0..6)) {
        let plan = hospital();
        let mut belief = Belief::uniform(Arc::clone(&plan));
        for (i, m) in moves.iter().enumerate() {
            belief.motion_update([m.0, m.1], 0);
            let cues: Vec<(Cue, Vec<f64>)> = names.iter().zip(&bearings).map(|(n, b)| (Cue::text(n, signnav::cue::Direction::Left), vec![*b])).collect();
            belief.sign_update(&cues);
            belief.openings_update(&[SeenOpening { bearing_deg: Some(bearings.get(i).copied().unwrap_or(0.0)), level_change: 0 }]);
            belief.plate_update(&names.iter().map(|s| s.to_string()).collect::<Vec<_>>());
            prop_assert!((belief.total() - 1.0).abs() < 1e-9);
            let top = belief.top();
            prop_assert!(top.probability.is_finite() && top.probability <= 1.0 + 1e-9);
        }
    }
}

#[test]
fn every_strategy_runs_on_every_map_and_signs_beats_the_baselines() {
    let tree = default_tree();
    let mut maps: Vec<PathBuf> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/maps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "geojson"))
        .collect();
    maps.sort();
    for path in maps {
        let plan = Arc::new(FloorPlan::load(&path).unwrap());
        let episodes = sample_episodes(&plan, 20, 5);
        let mut spl = std::collections::BTreeMap::new();
        for strategy in [
            Strategy::Signs,
            Strategy::Mapless,
            Strategy::Explore,
            Strategy::Oracle,
        ] {
            let reports = run_episodes(
                &plan,
                &tree,
                &episodes,
                strategy,
                "noisy",
                signnav::sim::Sensors::Noisy,
                900.0,
            )
            .unwrap();
            let s = summarize(
                &plan.name,
                strategy,
                "noisy",
                signnav::sim::Sensors::Noisy,
                &reports,
            );
            spl.insert(strategy.name(), s.mean_spl);
            match strategy {
                Strategy::Signs => {
                    assert!(
                        s.success_rate >= 0.95,
                        "{}: signs success {}",
                        plan.name,
                        s.success_rate
                    );
                    assert_eq!(s.wrong_localization_rate, 0.0, "{}", plan.name);
                    assert!(
                        s.correct_after_two_signs_rate.unwrap_or(0.0) >= 0.8,
                        "{}: {:?}",
                        plan.name,
                        s.correct_after_two_signs_rate
                    );
                    assert!(
                        reports.iter().all(|r| r.localized_after_signs.is_some()),
                        "{}: a signs episode never localized",
                        plan.name
                    );
                    let unjudged: Vec<String> = reports
                        .iter()
                        .filter(|r| correct_after_two_signs(r).is_none())
                        .map(|r| {
                            format!(
                                "{} from {} seed {}: {:?}",
                                r.goal,
                                r.start_node,
                                r.seed,
                                r.belief.first()
                            )
                        })
                        .collect();
                    assert!(unjudged.is_empty(), "{}: {unjudged:?}", plan.name);
                }
                // Without a floor plan the robot arrives only on what it reads: a room's
                // plate (in view, in range) or an area's "you are here" board; issue
                // "No floor plan" is about raising this.
                Strategy::Mapless => assert!(
                    s.success_rate >= 0.6,
                    "{}: mapless success {}",
                    plan.name,
                    s.success_rate
                ),
                Strategy::Oracle => assert_eq!(s.success_rate, 1.0),
                Strategy::Explore => assert!(reports
                    .iter()
                    .all(|r| r.signs_read == 0 && r.localized_after_signs.is_none())),
            }
        }
        assert!(
            spl["signs"] > spl["mapless"] && spl["mapless"] > spl["explore"],
            "{}: {spl:?}",
            plan.name
        );
    }
}

#[test]
fn bench_command_writes_json_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench.json");
    let plot = dir.path().join("spl.svg");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "-q",
            "bench",
            "--maps",
            "maps",
            "--episodes",
            "6",
            "--seed",
            "3",
            "--out",
            out.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let table = String::from_utf8_lossy(&run.stdout);
    for word in [
        "hospital",
        "mall",
        "campus",
        "signs",
        "mapless",
        "explore",
        "oracle",
        "sign-bound",
        "loc.after",
    ] {
        assert!(table.contains(word), "table lacks {word}: {table}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // Three maps: signs, no-boards, mapless, sign-bound, explore, oracle.
    assert_eq!(json["summaries"].as_array().unwrap().len(), 18);
    assert!(json["summaries"][0]
        .get("wrong_localization_rate")
        .is_some());
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

/// Runs `signnav ARGS OUT` from the repository, which must succeed, and reads the JSON it
/// wrote to `out`.
fn signnav_json(args: &[&str], out: &std::path::Path) -> serde_json::Value {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn belief_timing_times_the_maps_and_a_grid_and_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("timing.json");
    let json = signnav_json(
        &[
            "-q",
            "bench",
            "--maps",
            "maps",
            "--belief-timing",
            "400",
            "--out",
        ],
        &out,
    );
    let rows = json.as_array().unwrap();
    // The three fixture maps and a 20 x 20 grid.
    assert_eq!(rows.len(), 4, "{json}");
    let grid = &rows[3];
    assert_eq!(grid["route_nodes"], 400);
    assert_eq!(grid["hypotheses"], 400 * 36);
    for key in ["motion_ms", "openings_ms", "sign_ms"] {
        let (median, p90) = (
            grid[format!("{key}_median")].as_f64().unwrap(),
            grid[format!("{key}_p90")].as_f64().unwrap(),
        );
        assert!(median > 0.0 && p90 >= median, "{key}: {median} {p90}");
    }
}

#[test]
fn the_map_can_be_written_out() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("topomap.json");
    let map = signnav_json(&["-q", "mission", "--map-out"], &out);
    assert_eq!(map["format"], "signnav-topomap");
    let kinds: Vec<&str> = map["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"keyframe") && kinds.contains(&"sign") && kinds.contains(&"place"));
    let place = map["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["kind"] == "place" && n["floor_plan_place"] == "Tower B")
        .expect("Tower B linked");
    assert!(place["match_score"].as_f64().unwrap() >= 0.75);
    assert!(map["edges"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e["kind"] == "names"));
}
