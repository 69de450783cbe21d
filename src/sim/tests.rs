//! Unit tests of the simulated world: what its camera sees and how it drives.

use super::perception::OraclePerception;
use super::*;
use crate::floorplan::parse_floor_plan;

/// A corridor along x with a board at its end facing back down it, and a wall stub.
fn corridor(wall: bool) -> Arc<FloorPlan> {
    let wall_feature = if wall {
        r#",{"type":"Feature","properties":{"id":90,"metadata":{"kind":"wall"}},"geometry":{"type":"LineString","coordinates":[[20,-3],[20,3]]}}"#
    } else {
        ""
    };
    let text = format!(
        r#"{{"type":"FeatureCollection","features":[
        {{"type":"Feature","properties":{{"id":1}},"geometry":{{"type":"Point","coordinates":[0,0]}}}},
        {{"type":"Feature","properties":{{"id":2,"metadata":{{"name":"End"}}}},"geometry":{{"type":"Point","coordinates":[40,0]}}}},
        {{"type":"Feature","properties":{{"id":10,"startid":1,"endid":2}},"geometry":{{"type":"LineString","coordinates":[[0,0],[40,0]]}}}},
        {{"type":"Feature","properties":{{"id":11,"startid":2,"endid":1}},"geometry":{{"type":"LineString","coordinates":[[40,0],[0,0]]}}}},
        {{"type":"Feature","properties":{{"id":20,"metadata":{{"kind":"sign","facing_deg":180,"cues":[{{"place":"End","label":"text","dir":"locational"}}]}}}},"geometry":{{"type":"Point","coordinates":[41,0]}}}}
        {wall_feature}]}}"#
    );
    Arc::new(parse_floor_plan(&text, "corridor").unwrap())
}

fn world_at(plan: &Arc<FloorPlan>, x: f64, heading_deg: f64) -> SimWorld {
    let mut w = SimWorld::new(
        Arc::clone(plan),
        SimConfig {
            sensors: SensorNoise::IDEAL,
            odometry_noise: None,
            ..SimConfig::default()
        },
        0,
        heading_deg.to_radians(),
        1,
        Box::new(OraclePerception),
    );
    w.pose.x_m = x;
    w
}

#[test]
fn boards_are_seen_in_range_in_view_and_not_through_walls() {
    let plan = corridor(false);
    assert_eq!(
        world_at(&plan, 15.0, 0.0).sightings().len(),
        1,
        "26 m ahead: seen"
    );
    assert!(
        world_at(&plan, 5.0, 0.0).sightings().is_empty(),
        "36 m ahead: out of range"
    );
    assert!(
        world_at(&plan, 15.0, 180.0).sightings().is_empty(),
        "behind the camera"
    );
    assert!(
        world_at(&plan, 15.0, 50.0).sightings().is_empty(),
        "outside the 90 degree field of view"
    );
    assert_eq!(
        world_at(&plan, 15.0, 40.0).sightings().len(),
        1,
        "inside the field of view"
    );
    assert!(
        world_at(&plan, 40.5, 0.0).sightings().is_empty(),
        "too close: above the vertical field of view"
    );
    let walled = corridor(true);
    assert!(
        world_at(&walled, 15.0, 0.0).sightings().is_empty(),
        "behind a wall"
    );
    assert_eq!(
        world_at(&walled, 25.0, 0.0).sightings().len(),
        1,
        "past the wall"
    );
}

#[test]
fn boards_seen_from_behind_or_edge_on_are_not_seen() {
    let plan = corridor(false);
    // From beyond the board, looking back at its blank side.
    let mut w = world_at(&plan, 50.0, 180.0);
    w.pose.x_m = 55.0;
    assert!(w.sightings().is_empty());
    // 80 degrees off the board's normal.
    let mut w = world_at(&plan, 0.0, 0.0);
    w.pose.x_m = 41.0 - 3.0 * 80f64.to_radians().cos();
    w.pose.y_m = 3.0 * 80f64.to_radians().sin();
    w.pose.heading_rad = (-w.pose.y_m).atan2(41.0 - w.pose.x_m);
    assert!(w.sightings().is_empty());
}

#[test]
fn motion_follows_edges_at_speed_and_only_from_their_start() {
    let plan = corridor(false);
    let mut w = world_at(&plan, 0.0, 0.0);
    let opening = w.openings()[0].handle;
    let mut t = 0.0;
    loop {
        match w.drive(
            &MotionCommand::TakeOpening {
                opening,
                expect_m: None,
            },
            0.1,
        ) {
            MotionStatus::Running => t += 0.1,
            MotionStatus::Done { used_s } => {
                t += used_s;
                break;
            }
            MotionStatus::Blocked { reason } | MotionStatus::Aborted { reason } => {
                panic!("{reason}")
            }
        }
    }
    assert!((t - 40.0).abs() < 1e-6, "40 m at 1 m/s took {t} s");
    assert_eq!(w.on_graph, PlanPosition::Node(1));
    assert_eq!(w.location(), Location::Junction);
    // The handle was for the junction left behind: no longer valid.
    assert!(matches!(
        w.drive(
            &MotionCommand::TakeOpening {
                opening,
                expect_m: None
            },
            0.1
        ),
        MotionStatus::Blocked { .. }
    ));
}

#[test]
fn noisy_odometry_drifts_and_exact_does_not() {
    let plan = corridor(false);
    for noisy in [false, true] {
        let config = SimConfig {
            odometry_noise: noisy.then_some(OdometryNoise {
                distance_fraction: 0.05,
                heading_deg_per_m: 1.0,
                scale_bias: 0.02,
            }),
            sensors: SensorNoise::IDEAL,
            ..SimConfig::default()
        };
        let mut w = SimWorld::new(
            Arc::clone(&plan),
            config,
            0,
            0.0,
            3,
            Box::new(OraclePerception),
        );
        let opening = w.openings()[0].handle;
        while matches!(
            w.drive(
                &MotionCommand::TakeOpening {
                    opening,
                    expect_m: None
                },
                0.5
            ),
            MotionStatus::Running
        ) {}
        let error = w.odometry.distance_to(w.pose.x_m, w.pose.y_m);
        if noisy {
            assert!(error > 0.01, "noisy odometry did not drift");
        } else {
            assert!(error < 1e-9, "exact odometry drifted by {error}");
        }
    }
}
