//! The world boundary carries only what a robot's sensors give: no floor-plan index
//! reaches the core, handles are opaque, and runs with drifting sensors stay
//! deterministic per seed.

use signnav::bt::default_tree;
use signnav::floorplan::FloorPlan;
use signnav::mission::report::MissionReport;
use signnav::mission::{default_heading_rad, default_start, resolve_goal, Mission, MissionConfig};
use signnav::sim::perception::perception_by_name;
use signnav::sim::{Sensors, SimConfig, SimWorld};
use signnav::world::{MotionCommand, World, WorldRequest, WorldResponse};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

fn plan(name: &str) -> Arc<FloorPlan> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("maps/{name}.geojson"));
    Arc::new(FloorPlan::load(&path).unwrap())
}

/// Wraps a world and renames every opening handle it hands out to a scrambled number
/// (and back on the way in), so a core that read meaning into handles would decide
/// differently.
struct ScrambledHandles<W: World> {
    inner: W,
    salt: u64,
    to_inner: BTreeMap<u64, u64>,
}

impl<W: World> ScrambledHandles<W> {
    fn outer(&mut self, h: u64) -> u64 {
        let o = h
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(self.salt)
            .rotate_left(17);
        self.to_inner.insert(o, h);
        o
    }
}

impl<W: World> World for ScrambledHandles<W> {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        let request = match request {
            WorldRequest::Drive {
                command: MotionCommand::TakeOpening { opening },
                dt_s,
            } => WorldRequest::Drive {
                command: MotionCommand::TakeOpening {
                    opening: self.to_inner.get(opening).copied().unwrap_or(u64::MAX),
                },
                dt_s: *dt_s,
            },
            other => other.clone(),
        };
        let mut response = self.inner.handle(&request);
        if let WorldResponse::Localized {
            openings, location, ..
        } = &mut response
        {
            for o in openings.iter_mut() {
                o.handle = self.outer(o.handle);
            }
            if let signnav::world::Location::Corridor { opening, .. } = location {
                *opening = self.outer(*opening);
            }
        }
        response
    }
}

fn mission_report(
    plan: &Arc<FloorPlan>,
    goal: &str,
    seed: u64,
    salt: Option<u64>,
    record: bool,
) -> (MissionReport, Vec<String>) {
    let goal_place = resolve_goal(plan, goal).unwrap();
    let start = default_start(plan, goal_place).unwrap();
    let heading = default_heading_rad(plan, start);
    let mut sim = SimConfig::default();
    Sensors::Noisy.apply(&mut sim);
    let world = SimWorld::new(
        Arc::clone(plan),
        sim,
        start,
        heading,
        seed,
        perception_by_name("noisy").unwrap(),
    );
    let mut config = MissionConfig::new(goal, start);
    config.seed = seed;
    config.record = record;
    let tree = default_tree();
    let outcome = match salt {
        None => Mission::new(Arc::clone(plan), world, config)
            .unwrap()
            .run(&tree),
        Some(salt) => Mission::new(
            Arc::clone(plan),
            ScrambledHandles {
                inner: world,
                salt,
                to_inner: BTreeMap::new(),
            },
            config,
        )
        .unwrap()
        .run(&tree),
    };
    let lines = outcome
        .recording
        .iter()
        .map(|c| serde_json::to_string(&c.response).unwrap())
        .collect();
    (outcome.report, lines)
}

/// Event details name opening bearings, never handles, so scrambled handles must leave
/// every byte of the report alone.
#[test]
fn scrambled_opening_handles_change_no_decision() {
    for (map, goal) in [
        ("hospital", "Tower B"),
        ("mall", "Cinema"),
        ("campus", "Robotics Lab"),
    ] {
        let plan = plan(map);
        for seed in [3u64, 17] {
            let (plain, _) = mission_report(&plan, goal, seed, None, false);
            for salt in [1u64, 0xDEAD_BEEF] {
                let (scrambled, _) = mission_report(&plan, goal, seed, Some(salt), false);
                assert_eq!(
                    serde_json::to_string(&plain).unwrap(),
                    serde_json::to_string(&scrambled).unwrap(),
                    "{map} seed {seed} salt {salt}"
                );
            }
        }
    }
}

/// Nothing the world answers names a floor-plan node, edge or sign index: the JSON of
/// every response has no such key, and sighting ids are the tracker's (small, from 1),
/// not the map's sign feature ids.
#[test]
fn no_floor_plan_index_crosses_the_boundary() {
    let plan = plan("hospital");
    let (_, responses) = mission_report(&plan, "Tower B", 5, None, true);
    assert!(responses.len() > 100);
    let sign_ids: Vec<i64> = plan.signs.iter().map(|s| s.id).collect();
    for line in &responses {
        for key in ["\"node\"", "\"edge\"", "\"sign_id\"", "\"to_level\""] {
            assert!(!line.contains(key), "{key} in {line}");
        }
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        if v["response"] == "sightings" {
            for s in v["signs"].as_array().unwrap() {
                let id = s["track_id"].as_i64().unwrap();
                assert!((1..1000).contains(&id), "{line}");
            }
        }
    }
    // The tracker numbers boards in the order they were first seen, so its ids are not
    // the floor plan's (the hospital's signs have ids from 5000).
    assert!(sign_ids.iter().all(|&id| id >= 1000), "{sign_ids:?}");
}

#[test]
fn runs_with_drifting_sensors_are_byte_identical_per_seed() {
    let plan = plan("mall");
    let (a, ra) = mission_report(&plan, "Cinema", 9, None, true);
    let (b, rb) = mission_report(&plan, "Cinema", 9, None, true);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(ra, rb);
    // And drift is on: odometry and truth part ways.
    let (c, _) = mission_report(&plan, "Cinema", 10, None, false);
    assert_ne!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&c).unwrap()
    );
}
