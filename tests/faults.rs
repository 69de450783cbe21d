//! Missions that meet faults: boards that lie (`map perturb`'s faults) and a robot that
//! breaks (`sim::faults`). One deterministic mission per robot fault, checked for what the
//! world did and what the robot noticed; a property over random signage faults on
//! generated buildings: no mission ever declares a false arrival.

use signnav::bench::{run_episodes_reporting, sample_episodes, EpisodeSetup};
use signnav::bt::default_tree;
use signnav::floorplan::perturb::{perturb_geojson, SignageFaults};
use signnav::floorplan::{parse_floor_plan, FloorPlan, DEFAULT_MAP_GEOJSON};
use signnav::mission::report::{EventKind, MissionReport, StopReason};
use signnav::mission::{default_heading_rad, default_start, Mission, MissionConfig};
use signnav::sim::faults::{RobotFault, RobotFaultKind};
use signnav::sim::perception_models::perception_by_name;
use signnav::sim::{SimConfig, SimWorld};
use std::sync::Arc;

fn hospital() -> Arc<FloorPlan> {
    Arc::new(parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").unwrap())
}

/// The default mission (to Tower B from the farthest start) with one fault at `at_s`.
fn mission_with(fault: RobotFaultKind, at_s: f64, seed: u64) -> (MissionReport, SimWorld) {
    let plan = hospital();
    let goal = plan.find_place("Tower B").unwrap().0;
    let start = default_start(&plan, goal).unwrap();
    let heading = default_heading_rad(&plan, start);
    let config = SimConfig {
        fault: Some(RobotFault { kind: fault, at_s }),
        ..SimConfig::default()
    };
    let world = SimWorld::new(
        Arc::clone(&plan),
        config,
        start,
        heading,
        seed,
        perception_by_name("noisy").unwrap(),
    );
    let mut mission_config = MissionConfig::new("Tower B", start);
    mission_config.seed = seed;
    mission_config.start_yaw_deg = heading.to_degrees();
    let mission = Mission::new(Arc::clone(&plan), world, mission_config).unwrap();
    let (outcome, world) = mission.run_returning_world(&default_tree());
    (outcome.report, world)
}

/// Seconds of the mission not spent driving (at the simulator's speed).
fn idle_s(report: &MissionReport) -> f64 {
    report.sim_time_s - report.path_length_m / SimConfig::default().speed_mps
}

fn said(report: &MissionReport, kind: EventKind, needle: &str) -> bool {
    report
        .events
        .iter()
        .any(|e| e.kind == kind && e.detail.contains(needle))
}

#[test]
fn a_sign_reader_outage_is_waited_out_with_back_off_and_the_mission_arrives() {
    // The first board is read at about 29 s: the outage starts just before.
    let (report, world) = mission_with(RobotFaultKind::ParserOutage, 25.0, 0);
    assert!(
        world.fault_log().refused_requests >= 2,
        "{:?}",
        world.fault_log()
    );
    assert!(report.success, "{}", report.stop_reason);
    assert!(said(&report, EventKind::Outage, "asking again in 5 s"));
    assert!(said(&report, EventKind::Outage, "asking again in 10 s"));
    assert!(said(&report, EventKind::Outage, "answers again"));
    // Waited about the outage's length (60 s less the 4 s before the first read), in
    // bounded steps: not the whole time cap, not nothing.
    assert!(
        (40.0..=100.0).contains(&report.outage_wait_s),
        "waited {} s",
        report.outage_wait_s
    );
}

#[test]
fn a_camera_outage_is_said_and_navigation_goes_on() {
    let (report, world) = mission_with(RobotFaultKind::CameraOutage, 20.0, 0);
    assert!(world.fault_log().refused_requests >= 1);
    assert!(report.success, "{}", report.stop_reason);
    assert!(said(&report, EventKind::Outage, "camera"));
}

#[test]
fn a_closed_corridor_is_planned_around() {
    let (report, world) = mission_with(RobotFaultKind::BlockedCorridor, 20.0, 0);
    assert_eq!(world.fault_log().closed_edges.len(), 2, "both ways closed");
    assert!(said(&report, EventKind::Blocked, "closed (a fire door)"));
    assert!(said(&report, EventKind::Blocked, "planning around it"));
    assert!(report.success, "{}", report.stop_reason);
    // The way around is longer than the shortest path through the closed corridor.
    assert!(report.path_length_m > report.shortest_path_m * 1.05);
}

#[test]
fn a_stalled_drive_and_an_odometry_slip_are_survived() {
    let (report, world) = mission_with(RobotFaultKind::Stall, 10.0, 0);
    assert!(
        world.fault_log().stalled_steps >= 150,
        "{:?}",
        world.fault_log()
    );
    assert!(report.success, "{}", report.stop_reason);
    let (unstalled, _) = mission_with(RobotFaultKind::Stall, 1e9, 0);
    // Time spent not driving: the routes differ (the stall shifts what is seen when).
    assert!(
        idle_s(&report) >= idle_s(&unstalled) + 15.0,
        "the stall cost no time: idle {} s, without it {} s",
        idle_s(&report),
        idle_s(&unstalled)
    );
    let (report, world) = mission_with(RobotFaultKind::OdometrySlip, 40.0, 0);
    assert!(world.fault_log().slipped);
    assert!(report.success, "{}", report.stop_reason);
}

#[test]
fn aborted_motions_are_retried_with_a_doubling_wait_and_the_mission_arrives() {
    let (report, world) = mission_with(RobotFaultKind::MotionAbort, 10.0, 0);
    // 20 s of aborts, tried after 2, 4, 8 s: three or four aborts, not one per tick.
    let aborted = world.fault_log().aborted_motions;
    assert!((2..=5).contains(&aborted), "{:?}", world.fault_log());
    assert!(said(
        &report,
        EventKind::MotionRetry,
        "trying again in 2 s (retry 1 of 4)"
    ));
    assert!(said(
        &report,
        EventKind::MotionRetry,
        "trying again in 4 s (retry 2 of 4)"
    ));
    assert!(report.success, "{}", report.stop_reason);
    // The way was not given up on: nothing was marked blocked for an abort.
    assert!(!said(&report, EventKind::Blocked, "giving this way up"));
    let (unfaulted, _) = mission_with(RobotFaultKind::MotionAbort, 1e9, 0);
    assert!(
        idle_s(&report) >= idle_s(&unfaulted) + 10.0,
        "the aborts cost no time: idle {} s, without them {} s",
        idle_s(&report),
        idle_s(&unfaulted)
    );
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 12, ..Default::default() })]
    /// Under any mix of signage faults on a generated building, no mission declares an
    /// arrival the world's truth rejects, and every success is a true arrival.
    #[test]
    fn no_signage_fault_makes_a_false_arrival(
        seed in 0u64..1_000_000,
        remove in 0.0f64..0.6,
        wrong in 0.0f64..0.6,
        stale in 0.0f64..0.6,
        swap in 0.0f64..0.6,
        phantom in 0.0f64..0.6,
        contradictory in 0.0f64..0.6,
        occluded in 0.0f64..0.6,
    ) {
        use signnav::floorplan::generate::{generate, GenerateOptions};
        let options = GenerateOptions::mixed(seed);
        let options = GenerateOptions { junctions: options.junctions.min(50), levels: options.levels.min(2), ..options };
        let json = generate(&options).unwrap();
        let faults = SignageFaults {
            remove_signs: remove,
            wrong_cues: wrong,
            stale_names: stale,
            swap_cues: swap,
            phantom_places: phantom,
            contradictory,
            occluded,
        };
        let (json, _) = perturb_geojson(&json, &faults, seed);
        let plan = Arc::new(parse_floor_plan(&json.to_string(), "perturbed").unwrap());
        let episodes = sample_episodes(&plan, 3, seed);
        let reports = run_episodes_reporting(
            &plan,
            &default_tree(),
            &EpisodeSetup {
                episodes: &episodes,
                strategy: signnav::mission::Strategy::Signs,
                perception: "noisy",
                sensors: signnav::sim::Sensors::Noisy,
                max_time_s: 900.0,
                fault: None,
                read_every_board: false,
                opening_errors: Default::default(),
                plates: signnav::sim::plates::PlateModel::default(),
            },
            &|| {},
        )
        .unwrap();
        for r in &reports {
            proptest::prop_assert!(
                r.stop_reason != StopReason::WrongArrival,
                "{faults:?} seed {seed}: false arrival at {} from node {}", r.goal, r.start_node
            );
            proptest::prop_assert!(!r.success || r.stop_reason == StopReason::Arrived);
        }
    }
}

/// Boards with most arrows turned: once the robot is sure where it is, the floor plan
/// contradicts them, and they are reported as suspect and left out; the mission still
/// arrives, and a clean building flags (almost) none.
#[test]
fn boards_the_plan_contradicts_are_reported_as_suspect() {
    let original: serde_json::Value = serde_json::from_str(DEFAULT_MAP_GEOJSON).unwrap();
    let faults = SignageFaults {
        wrong_cues: 0.7,
        ..Default::default()
    };
    let (lying, _) = perturb_geojson(&original, &faults, 3);
    let count_suspects = |json: &serde_json::Value| -> (usize, usize, usize) {
        let plan = Arc::new(parse_floor_plan(&json.to_string(), "hospital").unwrap());
        let episodes = sample_episodes(&plan, 30, 11);
        let reports = run_episodes_reporting(
            &plan,
            &default_tree(),
            &EpisodeSetup {
                episodes: &episodes,
                strategy: signnav::mission::Strategy::Signs,
                perception: "oracle",
                sensors: signnav::sim::Sensors::Noisy,
                max_time_s: 900.0,
                fault: None,
                read_every_board: false,
                opening_errors: Default::default(),
                plates: signnav::sim::plates::PlateModel::default(),
            },
            &|| {},
        )
        .unwrap();
        let suspects = reports.iter().map(|r| r.suspect_signs.len()).sum();
        let reads = reports.iter().map(|r| r.signs_read).sum();
        let successes = reports.iter().filter(|r| r.success).count();
        (suspects, reads, successes)
    };
    let (suspects, reads, successes) = count_suspects(&lying);
    assert!(
        suspects * 10 >= reads,
        "{suspects} suspects of {reads} reads"
    );
    assert!(successes >= 28, "{successes}/30 arrived");
    let (clean_suspects, clean_reads, _) = count_suspects(&original);
    assert!(
        clean_suspects * 50 <= clean_reads,
        "{clean_suspects} suspects of {clean_reads} reads on true boards"
    );
}

/// One run per signage fault at half the boards or cues: the boards carry the fault's
/// mark, the robot still arrives, and never falsely.
#[test]
fn every_signage_fault_is_survived_without_a_false_arrival() {
    let original: serde_json::Value = serde_json::from_str(DEFAULT_MAP_GEOJSON).unwrap();
    let half = 0.5;
    for (name, faults, mark) in [
        (
            "remove",
            SignageFaults {
                remove_signs: half,
                ..Default::default()
            },
            None,
        ),
        (
            "wrong",
            SignageFaults {
                wrong_cues: half,
                ..Default::default()
            },
            Some("wrong_cue"),
        ),
        (
            "stale",
            SignageFaults {
                stale_names: half,
                ..Default::default()
            },
            Some("stale_name"),
        ),
        (
            "swap",
            SignageFaults {
                swap_cues: half,
                ..Default::default()
            },
            Some("swapped_cues"),
        ),
        (
            "phantom",
            SignageFaults {
                phantom_places: half,
                ..Default::default()
            },
            Some("phantom_place"),
        ),
        (
            "contradictory",
            SignageFaults {
                contradictory: half,
                ..Default::default()
            },
            Some("contradicts_neighbour"),
        ),
    ] {
        let (json, summary) = perturb_geojson(&original, &faults, 5);
        if let Some(mark) = mark {
            let marked = json["features"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|f| {
                    f.pointer("/properties/metadata/fault")
                        .and_then(|v| v.as_array())
                        .is_some_and(|a| a.iter().any(|m| m == mark))
                })
                .count();
            assert!(marked > 0, "{name}: no board marked {mark} ({summary:?})");
        } else {
            assert!(summary.removed > 0, "{name}: {summary:?}");
        }
        let plan = Arc::new(parse_floor_plan(&json.to_string(), "hospital").unwrap());
        let episodes = sample_episodes(&plan, 10, 21);
        let reports = run_episodes_reporting(
            &plan,
            &default_tree(),
            &EpisodeSetup {
                episodes: &episodes,
                strategy: signnav::mission::Strategy::Signs,
                perception: "noisy",
                sensors: signnav::sim::Sensors::Noisy,
                max_time_s: 900.0,
                fault: None,
                read_every_board: false,
                opening_errors: Default::default(),
                plates: signnav::sim::plates::PlateModel::default(),
            },
            &|| {},
        )
        .unwrap();
        let arrived = reports.iter().filter(|r| r.success).count();
        assert!(arrived >= 9, "{name}: {arrived}/10 arrived");
        assert!(
            reports
                .iter()
                .all(|r| r.stop_reason != StopReason::WrongArrival),
            "{name}: a false arrival"
        );
    }
}
