//! Door plates as a camera reads them, in a whole mission: a robot that stops at a door
//! whose plate is on the side wall cannot read it looking down the corridor; it arrives
//! only after turning to it (`mission::arrival`'s look round).

use signnav::bt::default_tree;
use signnav::floorplan::FloorPlan;
use signnav::mission::report::EventKind;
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
    let report = outcome.report;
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
    // It arrived on the plate, not on the sure belief (the plate is there to read).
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
