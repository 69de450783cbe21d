//! `sim-robot`'s side of the level interface (`ros::levels`): ride requests heard on
//! `/signnav/level_request`, the lift or stairs edge ridden for the time its travel takes,
//! and the level state it publishes (the ways it can take where it stands, the ride's
//! phase).

use crate::floorplan::FloorPlan;
use crate::sim::camera_render::CameraPose;
use std::time::{Duration, Instant};

/// Where a ride ends.
pub(super) struct RideEnd {
    pub(super) x_m: f64,
    pub(super) y_m: f64,
    pub(super) level: i64,
    pub(super) travel_m: f64,
}

/// The robot's side of the level interface (`ros::levels`): rides requested and made.
#[derive(Default)]
pub(super) struct LevelRides {
    /// The ride under way: its request, the lift or stairs edge, when it ends.
    riding: Option<(u64, usize, Instant)>,
    last: Option<(u64, crate::ros::levels::RidePhase, Option<String>)>,
}

/// Ride speed: a lift or stairs edge's travel cost (metres) at 1 m/s, 2 to 60 s.
const RIDE_MPS: f64 = 1.0;

impl LevelRides {
    pub(super) fn riding(&self) -> bool {
        self.riding.is_some()
    }

    pub(super) fn hear(&mut self, plan: &FloorPlan, pose: &CameraPose, text: &str) {
        use crate::ros::levels::RidePhase;
        let request = match crate::ros::levels::parse_request(text) {
            Ok(r) => r,
            Err(e) => {
                tracing::warn!("level request refused: {e}");
                return;
            }
        };
        let refuse = |why: String| (request.request_id, RidePhase::Refused, Some(why));
        if self.riding.is_some() {
            self.last = Some(refuse("a ride is under way".into()));
            return;
        }
        let ways = crate::ros::levels::plan_level_ways(plan, pose.x_m, pose.y_m, pose.level);
        match ways
            .iter()
            .find(|(_, w)| w.level_change == request.level_change)
        {
            Some(&(edge, _)) => {
                let ride_s = (FloorPlan::travel_m(&plan.edges[edge]) / RIDE_MPS).clamp(2.0, 60.0);
                self.riding = Some((
                    request.request_id,
                    edge,
                    Instant::now() + Duration::from_secs_f64(ride_s),
                ));
                self.last = Some((request.request_id, RidePhase::Moving, None));
            }
            None => {
                self.last = Some(refuse(format!(
                    "no lift or stairs going {:+} levels where the robot stands",
                    request.level_change
                )))
            }
        }
    }

    /// The end of the ride under way, once it is over.
    pub(super) fn ride_over(&mut self, plan: &FloorPlan) -> Option<RideEnd> {
        let (id, edge, ends) = self.riding?;
        if Instant::now() < ends {
            return None;
        }
        self.riding = None;
        self.last = Some((id, crate::ros::levels::RidePhase::Arrived, None));
        let end = &plan.nodes[plan.edge_end(edge)];
        Some(RideEnd {
            x_m: end.x_m,
            y_m: end.y_m,
            level: end.level,
            travel_m: FloorPlan::travel_m(&plan.edges[edge]),
        })
    }

    pub(super) fn state(
        &self,
        plan: &FloorPlan,
        pose: &CameraPose,
        odom_from_map_rad: f64,
    ) -> crate::ros::levels::LevelState {
        let ways_here = if self.riding.is_some() {
            Vec::new()
        } else {
            crate::ros::levels::plan_level_ways(plan, pose.x_m, pose.y_m, pose.level)
                .into_iter()
                .map(|(_, mut w)| {
                    w.bearing_deg = w
                        .bearing_deg
                        .map(|b| crate::geometry::wrap_deg(b - odom_from_map_rad.to_degrees()));
                    w
                })
                .collect()
        };
        let (request_id, phase, reason) = match &self.last {
            Some((id, phase, reason)) => (Some(*id), Some(*phase), reason.clone()),
            None => (None, None, None),
        };
        crate::ros::levels::LevelState {
            level: pose.level,
            ways_here,
            request_id,
            phase,
            reason,
        }
    }
}
