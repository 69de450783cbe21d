//! Door plates as a camera reads them, in a whole mission: a robot that stops at a door
//! whose plate is on the side wall cannot read it looking down the corridor; it arrives
//! only after turning to it (`mission::arrival`'s look round). Once in the geometric
//! simulator, once with the rendered camera: there the plate is drawn beside the door,
//! and only the OCR of its pixels reads it (the real PP-OCR models of
//! `scripts/fetch_models.sh`, which the test command runs).

use signnav::bt::default_tree;
use signnav::floorplan::FloorPlan;
use signnav::mission::report::{EventKind, MissionReport};
use signnav::mission::{Mission, MissionConfig, Strategy};
use signnav::sim::perception::OraclePerception;
use signnav::sim::{SensorNoise, SimConfig, SimWorld};
use signnav::world::{World, WorldRequest, WorldResponse};
use std::path::PathBuf;
use std::sync::Arc;

fn plan() -> Arc<FloorPlan> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/plates/door_on_the_line.geojson");
    Arc::new(FloorPlan::load(&path).expect("fixture loads"))
}

fn world(plan: &Arc<FloorPlan>, start: usize) -> SimWorld {
    SimWorld::new(
        Arc::clone(plan),
        SimConfig {
            sensors: SensorNoise::IDEAL,
            odometry_noise: None,
            ..SimConfig::default()
        },
        start,
        0.0,
        3,
        Box::new(OraclePerception),
    )
}

#[test]
fn a_mission_reads_the_goals_plate_only_after_turning_to_it() {
    let plan = plan();
    let start = plan.node_index(1).expect("node 1");
    let door = plan.node_index(2).expect("node 2");
    // Standing at the door facing down the corridor, the plate is not in view.
    let mut at_door = world(&plan, door);
    match at_door.handle(&WorldRequest::PlacePlates) {
        WorldResponse::PlacePlates { names } => assert!(names.is_empty(), "{names:?}"),
        other => panic!("{other:?}"),
    }
    let mut config = MissionConfig::new("Room 5", start);
    config.strategy = Strategy::Oracle;
    config.seed = 3;
    let outcome = Mission::new(Arc::clone(&plan), world(&plan, start), config)
        .expect("mission")
        .run(&default_tree());
    assert_arrived_on_the_plate_after_a_look_round(&outcome.report);
}

/// The mission arrived with no plate of the goal read, on the sure belief.
fn assert_arrived_on_the_sure_belief(report: &MissionReport) {
    assert!(report.success, "{:?}", report.events);
    assert!(
        report
            .events
            .iter()
            .any(|e| e.kind == EventKind::Plate && e.detail.contains("no plate of the goal")),
        "{:?}",
        report.events
    );
}

/// The mission arrived, turned on the spot (a look round) before it did, and arrived on
/// the goal's plate, not on the sure belief (the plate is there to read).
fn assert_arrived_on_the_plate_after_a_look_round(report: &MissionReport) {
    assert!(report.success, "{:?}", report.events);
    let turn = report
        .events
        .iter()
        .position(|e| e.kind == EventKind::GoalChosen && e.detail.contains("turn on the spot"));
    let arrived = report
        .events
        .iter()
        .position(|e| e.kind == EventKind::Arrived);
    assert!(
        matches!((turn, arrived), (Some(t), Some(a)) if t < a),
        "no look round before arriving: {:?}",
        report.events
    );
    assert!(
        !report
            .events
            .iter()
            .any(|e| e.kind == EventKind::Plate && e.detail.contains("no plate of the goal")),
        "{:?}",
        report.events
    );
}

#[test]
fn with_plates_off_the_sure_belief_arrives_after_the_look_round() {
    let plan = plan();
    let start = plan.node_index(1).expect("node 1");
    let mut sim = SimConfig {
        sensors: SensorNoise::IDEAL,
        odometry_noise: None,
        ..SimConfig::default()
    };
    sim.plates = signnav::sim::plates::PlateModel::Off;
    let world = SimWorld::new(
        Arc::clone(&plan),
        sim,
        start,
        0.0,
        3,
        Box::new(OraclePerception),
    );
    let mut config = MissionConfig::new("Room 5", start);
    config.strategy = Strategy::Oracle;
    let report = Mission::new(Arc::clone(&plan), world, config)
        .expect("mission")
        .run(&default_tree())
        .report;
    assert_arrived_on_the_sure_belief(&report);
}

fn models() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".cache/models");
    assert!(
        dir.join(signnav::perception::ocr::DET_FILE).is_file(),
        "OCR models missing in {}: run `bash scripts/fetch_models.sh` (scripts/test.sh does)",
        dir.display()
    );
    dir
}

/// The plate fixture's world seen through the rendered camera, plates by `plates`.
fn rendered_world(
    plan: &Arc<FloorPlan>,
    start: usize,
    plates: signnav::sim::plates::PlateModel,
) -> SimWorld {
    let mut sim = SimConfig {
        sensors: SensorNoise::IDEAL,
        odometry_noise: None,
        ..SimConfig::default()
    };
    sim.plates = plates;
    let camera = signnav::sim::rendered::RenderedCamera::new(&models(), plan.place_names(), None)
        .expect("the OCR models load");
    SimWorld::new(
        Arc::clone(plan),
        sim,
        start,
        0.0,
        3,
        Box::new(OraclePerception),
    )
    .with_rendered_camera(camera)
}

fn rendered_mission(plates: signnav::sim::plates::PlateModel) -> MissionReport {
    let plan = plan();
    let start = plan.node_index(1).expect("node 1");
    let world = rendered_world(&plan, start, plates);
    let mut config = MissionConfig::new("Room 5", start);
    config.strategy = Strategy::Oracle;
    config.seed = 3;
    let mission = Mission::new(Arc::clone(&plan), world, config).expect("mission");
    let (outcome, world) = mission.run_returning_world(&default_tree());
    let mut report = outcome.report;
    report.rendered = world.rendered_stats();
    report
}

#[test]
fn the_rendered_camera_reads_the_goals_plate_from_pixels_only_after_turning_to_it() {
    let plan = plan();
    let door = plan.node_index(2).expect("node 2");
    // At the door, looking down the corridor: the plate on the side wall is out of the
    // frame, so the OCR reads no plate.
    let mut at_door = rendered_world(&plan, door, signnav::sim::plates::PlateModel::Rooms);
    match at_door.handle(&WorldRequest::PlacePlates) {
        WorldResponse::PlacePlates { names } => assert!(names.is_empty(), "{names:?}"),
        other => panic!("{other:?}"),
    }
    let report = rendered_mission(signnav::sim::plates::PlateModel::Rooms);
    // It arrived on the plate its frames showed, after turning to it.
    assert_arrived_on_the_plate_after_a_look_round(&report);
    let stats = report.rendered.expect("rendered stats");
    assert!(stats.plates_seen >= 1, "{stats:?}");
    assert!(stats.plate_readings >= 1, "{stats:?}");
    // The plate is no board: the robot never turned aside to read it.
    assert_eq!(stats.crops, 0, "{stats:?}");
}

#[test]
fn with_no_plate_drawn_the_rendered_camera_reads_none_and_the_belief_arrives() {
    let report = rendered_mission(signnav::sim::plates::PlateModel::Off);
    assert_arrived_on_the_sure_belief(&report);
    let stats = report.rendered.expect("rendered stats");
    assert_eq!(
        (stats.plates_seen, stats.plate_readings),
        (0, 0),
        "{stats:?}"
    );
}
