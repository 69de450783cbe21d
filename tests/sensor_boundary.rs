//! The world boundary carries only what a robot's sensors give: no floor-plan index
//! reaches the core, handles are opaque, and runs with drifting sensors stay
//! deterministic per seed.

use signnav::bt::default_tree;
use signnav::floorplan::FloorPlan;
use signnav::mission::report::MissionReport;
use signnav::mission::{default_heading_rad, default_start, resolve_goal, Mission, MissionConfig};
use signnav::sim::perception_models::perception_by_name;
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
    /// Scramble the board tracker's ids too (and back in `ReadSign`).
    tracks: bool,
    track_to_inner: BTreeMap<i64, i64>,
    /// What the inner world was asked, in order (the decisions, in its own handles).
    inner_requests: Vec<String>,
    /// The reasons of every blocked or aborted motion the world answered.
    motion_reasons: Vec<String>,
}

impl<W: World> ScrambledHandles<W> {
    fn new(inner: W, salt: u64, tracks: bool) -> Self {
        ScrambledHandles {
            inner,
            salt,
            to_inner: BTreeMap::new(),
            tracks,
            track_to_inner: BTreeMap::new(),
            inner_requests: Vec::new(),
            motion_reasons: Vec::new(),
        }
    }

    fn outer(&mut self, h: u64) -> u64 {
        let o = h
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(self.salt)
            .rotate_left(17);
        self.to_inner.insert(o, h);
        o
    }

    fn outer_track(&mut self, id: i64) -> i64 {
        if !self.tracks {
            return id;
        }
        let o = ((id as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9) ^ self.salt) >> 2;
        let o = o as i64 + 1;
        self.track_to_inner.insert(o, id);
        o
    }
}

impl<W: World> World for ScrambledHandles<W> {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        let request = match request {
            WorldRequest::Drive {
                command: MotionCommand::TakeOpening { opening, expect_m },
                dt_s,
            } => WorldRequest::Drive {
                command: MotionCommand::TakeOpening {
                    opening: self.to_inner.get(opening).copied().unwrap_or(u64::MAX),
                    expect_m: *expect_m,
                },
                dt_s: *dt_s,
            },
            WorldRequest::ReadSign { track_id } if self.tracks => WorldRequest::ReadSign {
                track_id: self.track_to_inner.get(track_id).copied().unwrap_or(-1),
            },
            other => other.clone(),
        };
        if !matches!(request, WorldRequest::GroundTruth) {
            self.inner_requests
                .push(serde_json::to_string(&request).unwrap());
        }
        let mut response = self.inner.handle(&request);
        match &mut response {
            WorldResponse::Motion {
                status:
                    signnav::world::MotionStatus::Blocked { reason }
                    | signnav::world::MotionStatus::Aborted { reason },
            } => self.motion_reasons.push(reason.clone()),
            WorldResponse::Sightings { signs } => {
                for s in signs.iter_mut() {
                    s.track_id = self.outer_track(s.track_id);
                }
            }
            WorldResponse::Reading { result: Ok(r) } => r.track_id = self.outer_track(r.track_id),
            _ => {}
        }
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

/// What a scrambled run leaves to check: the inner world's requests and the reasons of
/// its blocked motions.
type Scrambled = (Vec<String>, Vec<String>);

fn mission_report(
    plan: &Arc<FloorPlan>,
    goal: &str,
    seed: u64,
    salt: Option<u64>,
    record: bool,
) -> (MissionReport, Vec<String>) {
    let (report, lines, _) = scrambled_mission(plan, goal, seed, salt, false, record);
    (report, lines)
}

fn scrambled_mission(
    plan: &Arc<FloorPlan>,
    goal: &str,
    seed: u64,
    salt: Option<u64>,
    tracks: bool,
    record: bool,
) -> (MissionReport, Vec<String>, Scrambled) {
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
    let (outcome, scrambled) = match salt {
        None => (
            Mission::new(Arc::clone(plan), world, config)
                .unwrap()
                .run(&tree),
            (Vec::new(), Vec::new()),
        ),
        Some(salt) => {
            let (outcome, world) = Mission::new(
                Arc::clone(plan),
                ScrambledHandles::new(world, salt, tracks),
                config,
            )
            .unwrap()
            .run_returning_world(&tree);
            (outcome, (world.inner_requests, world.motion_reasons))
        }
    };
    let lines = outcome
        .recording
        .iter()
        .map(|c| serde_json::to_string(&c.response).unwrap())
        .collect();
    (outcome.report, lines, scrambled)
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

/// The board tracker's ids are opaque too: scrambling them (and the opening handles)
/// leaves every request the world receives, in its own handles and ids, the same, so no
/// decision read meaning into them. And no blocked or aborted motion's reason repeats a
/// handle (a reason reaches the report's events).
#[test]
fn scrambled_tracker_ids_change_no_request_and_reasons_carry_no_handle() {
    for (map, goal) in [("hospital", "Tower B"), ("mall", "Cinema")] {
        let plan = plan(map);
        for seed in [4u64, 21] {
            let (_, _, (plain, _)) = scrambled_mission(&plan, goal, seed, Some(0), false, false);
            let (report, _, (scrambled, reasons)) =
                scrambled_mission(&plan, goal, seed, Some(0x5EED), true, false);
            assert!(report.signs_read > 0, "{map} seed {seed}: no board read");
            assert_eq!(plain.len(), scrambled.len(), "{map} seed {seed}");
            assert!(plain == scrambled, "{map} seed {seed}: the requests differ");
            for reason in &reasons {
                let after = reason.split("opening ").skip(1);
                assert!(
                    after
                        .into_iter()
                        .all(|rest| !rest.starts_with(|c: char| c.is_ascii_digit())),
                    "a motion reason names a handle: {reason}"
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
}

/// Drift is on by default: driven along a corridor, the odometry's displacement parts
/// from the world's truth by more than rounding, and by the amount the noise model gives
/// (a few percent of the distance), not by an arbitrary jump.
#[test]
fn default_odometry_drifts_from_the_worlds_truth() {
    let plan = plan("mall");
    let mut sim = SimConfig::default();
    Sensors::Noisy.apply(&mut sim);
    let start = 0;
    let heading = default_heading_rad(&plan, start);
    let mut world = SimWorld::new(
        Arc::clone(&plan),
        sim,
        start,
        heading,
        7,
        perception_by_name("noisy").unwrap(),
    );
    let odometry = |w: &mut SimWorld| match w.handle(&WorldRequest::Localize) {
        WorldResponse::Localized {
            odometry, openings, ..
        } => (odometry, openings),
        other => panic!("{other:?}"),
    };
    let (odo0, _) = odometry(&mut world);
    let truth0 = world.pose();
    let mut worst_gap_share: f64 = 0.0;
    let mut driven_m = 0.0;
    for _leg in 0..6 {
        let (_, openings) = odometry(&mut world);
        let Some(o) = openings.first() else { break };
        let command = MotionCommand::TakeOpening {
            opening: o.handle,
            expect_m: None,
        };
        for _ in 0..2000 {
            match world.handle(&WorldRequest::Drive {
                command: command.clone(),
                dt_s: 0.1,
            }) {
                WorldResponse::Motion {
                    status: signnav::world::MotionStatus::Running,
                } => {}
                _ => break,
            }
        }
        let (odo, _) = odometry(&mut world);
        let truth = world.pose();
        let odo_m = (odo.x_m - odo0.x_m).hypot(odo.y_m - odo0.y_m);
        let true_m = (truth.x_m - truth0.x_m).hypot(truth.y_m - truth0.y_m);
        driven_m = true_m;
        if true_m > 5.0 {
            worst_gap_share = worst_gap_share.max((odo_m - true_m).abs() / true_m);
        }
    }
    assert!(driven_m > 5.0, "the robot did not get anywhere");
    assert!(
        worst_gap_share > 1e-4,
        "odometry followed the truth exactly (gap share {worst_gap_share})"
    );
    assert!(
        worst_gap_share < 0.2,
        "odometry parted from the truth by {worst_gap_share} of the distance"
    );
}

/// Follows every corridor of `plan` by laser alone, as `ros mission` does on a robot:
/// from each route node along each walkable edge, a robot moving 0.1 m per scan towards
/// each goal until [`CorridorFollow`] says it is at a junction. Returns, per traversal,
/// the distance from the stop to the edge's end node and to the nearest route node.
fn follow_every_corridor(plan: &FloorPlan, hinted: bool, seed: u64) -> Vec<(f64, f64)> {
    use rand::SeedableRng;
    use signnav::perception::corridor_follow::{CorridorFollow, FollowStep};
    use signnav::perception::scan::Scan;
    let corridors = signnav::sim::corridors::CorridorSpace::from_plan(
        plan,
        signnav::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M,
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for n in plan.route_nodes() {
        for e in plan.outgoing_walkable(n) {
            let m = plan.edge_end(e);
            let (Some(b), a, z) = (plan.edge_bearing_deg(e), &plan.nodes[n], &plan.nodes[m]) else {
                continue;
            };
            if a.level != z.level {
                continue;
            }
            let length = (z.x_m - a.x_m).hypot(z.y_m - a.y_m);
            let follow = CorridorFollow::new(b, [a.x_m, a.y_m], hinted.then_some(length));
            let mut p = signnav::geometry::Pose2 {
                x_m: a.x_m,
                y_m: a.y_m,
                heading_rad: b.to_radians(),
                level: a.level,
            };
            for _ in 0..2000 {
                let ranges = signnav::sim::sensors::laser_scan(&corridors, &p, &mut rng);
                let scan = Scan::all_round(&ranges, signnav::sim::sensors::LASER_RANGE_M);
                match follow.step(&p, &scan) {
                    FollowStep::Arrived { .. } => break,
                    FollowStep::Drive { goal_m, .. } => {
                        let (dx, dy) = (goal_m[0] - p.x_m, goal_m[1] - p.y_m);
                        let d = dx.hypot(dy);
                        if d > 1e-9 {
                            let step = d.min(0.1);
                            p.heading_rad = dy.atan2(dx);
                            p.x_m += dx / d * step;
                            p.y_m += dy / d * step;
                        }
                    }
                }
            }
            let nearest = plan
                .route_nodes()
                .filter(|&k| plan.nodes[k].level == p.level)
                .map(|k| p.distance_to(plan.nodes[k].x_m, plan.nodes[k].y_m))
                .fold(f64::INFINITY, f64::min);
            out.push((p.distance_to(z.x_m, z.y_m), nearest));
        }
    }
    out
}

/// Measured (seed 3): with the belief's expected length, 0.955 / 1.000 / 1.000 of the
/// hospital's, campus' and mall's corridors end within 1 m of the edge's node (0.909 /
/// 0.850 / 0.940 before side ways counted only near the expected junction: the misses
/// stopped ~2 m short where a diagonal corridor joins); by laser alone 0.773 / 0.700 /
/// 0.780 (it also drives on through nodes that are no junction).
#[test]
fn corridor_following_by_laser_stops_at_the_floor_plans_junctions() {
    for name in ["hospital", "campus", "mall"] {
        let plan = plan(name);
        for hinted in [false, true] {
            let stops = follow_every_corridor(&plan, hinted, 3);
            let n = stops.len() as f64;
            let share = |m: f64| stops.iter().filter(|(e, _)| *e <= m).count() as f64 / n;
            let (within_1, within_3) = (share(1.0), share(3.0));
            eprintln!("{name} hinted={hinted}: {n} corridors, end node within 1 m {within_1:.3}, 3 m {within_3:.3}");
            if hinted {
                assert!(
                    within_1 >= 0.93 && within_3 >= 0.95,
                    "{name}: {within_1} {within_3}"
                );
            } else {
                assert!(within_1 >= 0.65, "{name}: {within_1}");
            }
        }
    }
}
