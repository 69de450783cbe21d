//! The boundary between the core (tree, map, navigation) and whatever moves the robot:
//! the simulator, a recording being replayed, or a real robot over ROS 2.
//!
//! The core talks to a world only through [`World::handle`] with a [`WorldRequest`], and
//! gets a [`WorldResponse`] back. Keeping the boundary one enum wide is what makes
//! recording and replay exact: a recording is the sequence of requests and responses,
//! and replaying serves the responses back in order.

use crate::cue::Cue;
use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};

/// Where the robot is relative to the route graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "on", rename_all = "snake_case")]
pub enum GraphLocation {
    /// At a route node (index into `FloorPlan::nodes`).
    Node { node: usize },
    /// On a walkable edge (index into `FloorPlan::edges`), `along_m` from its start.
    Edge { edge: usize, along_m: f64 },
    /// Off the graph, on a servo detour.
    OffGraph,
}

/// A motion command. At most one is active at a time; a new one replaces the old.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MotionCommand {
    /// Walk a walkable edge from its start node to its end node.
    FollowEdge { edge: usize },
    /// Leave the graph and drive straight to a pose (the servo viewpoint), given in the
    /// odometry frame.
    DriveToPose {
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
    },
    /// Drive straight back onto the graph at a route node.
    RejoinGraph { node: usize },
    /// Drive straight back onto the graph at the nearest route node (after a servo
    /// detour, when the robot does not know where it is on the floor plan).
    RejoinNearest,
}

/// A corridor leaving the node the robot stands at, as its sensors see it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Handle of the walkable edge (index into `FloorPlan::edges`) for `FollowEdge`.
    pub edge: usize,
    /// Bearing in the odometry frame, degrees; `None` for a lift or stairs shaft.
    pub bearing_deg: Option<f64>,
    /// Level the opening leads to (differs from the robot's for lifts and stairs).
    pub to_level: i64,
}

/// Progress of the active motion command after a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum MotionStatus {
    Running,
    /// The command finished; `used_s` of the step's time was spent moving.
    Done {
        used_s: f64,
    },
    Blocked {
        reason: String,
    },
}

/// A sign's board as seen: its plane in the map frame, estimated from depth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignPlane {
    /// Board centre, metres, map frame (z up from the floor).
    pub centroid_m: [f64; 3],
    /// Unit normal of the board pointing out of its face (towards a reader).
    pub normal: [f64; 3],
    pub width_m: f64,
    pub height_m: f64,
}

/// A sign the camera sees now (it passed the trigger).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignSighting {
    /// Feature id of the sign.
    pub sign_id: i64,
    pub distance_m: f64,
    /// Angle between the board's normal and the direction to the camera.
    pub view_angle_deg: f64,
    pub plane: SignPlane,
}

/// What a parser read off a sign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignReading {
    pub sign_id: i64,
    pub cues: Vec<Cue>,
    /// Problems with this reading (unknown labels, empty answers...), kept, not dropped.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "request", rename_all = "snake_case")]
pub enum WorldRequest {
    /// Odometry pose (in the odometry frame, which need not be the map's), where on the
    /// graph the robot is as an opaque handle, and the corridors leaving its node.
    Localize,
    /// Signs the trigger fires on in the current camera frame.
    Sightings,
    /// Names of places whose plates (door signs) the robot reads where it stands.
    PlacePlates,
    /// Execute the command for `dt_s` seconds.
    Drive { command: MotionCommand, dt_s: f64 },
    /// Cancel all motion.
    Stop,
    /// Parse a sign from the current viewpoint.
    ReadSign { sign_id: i64 },
    /// The true pose, where the world knows it (simulation), for scoring only.
    GroundTruth,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "response", rename_all = "snake_case")]
pub enum WorldResponse {
    Localized {
        odometry: Pose2,
        location: GraphLocation,
        /// Corridors leaving the node the robot is at (empty elsewhere).
        #[serde(default)]
        openings: Vec<Opening>,
    },
    Sightings {
        signs: Vec<SignSighting>,
    },
    PlacePlates {
        names: Vec<String>,
    },
    Motion {
        status: MotionStatus,
    },
    Stopped,
    Reading {
        result: Result<SignReading, String>,
    },
    GroundTruth {
        pose: Option<Pose2>,
    },
    /// The world could not answer (a replay that ran out, a dropped connection).
    Unavailable {
        reason: String,
    },
}

/// Something the core can drive.
pub trait World {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse;
}

/// What every world adapter works out the same way from the floor plan.
pub mod on_plan {
    use super::{GraphLocation, Opening};
    use crate::floorplan::FloorPlan;
    use crate::geometry::Pose2;

    /// Corridors leaving `node`, bearings turned by `odom_from_map_deg` into the
    /// odometry frame.
    pub fn openings(plan: &FloorPlan, node: usize, odom_from_map_deg: f64) -> Vec<Opening> {
        plan.outgoing_walkable(node)
            .into_iter()
            .map(|e| Opening {
                edge: e,
                bearing_deg: plan
                    .edge_bearing_deg(e)
                    .map(|b| crate::geometry::wrap_deg(b + odom_from_map_deg)),
                to_level: plan.nodes[plan.edge_end(e)].level,
            })
            .collect()
    }

    /// Names of the places whose plates are legible from `pose` (map frame): an access
    /// node on its level within `radius_m`. Sorted, each once.
    pub fn place_plates(plan: &FloorPlan, pose: &Pose2, radius_m: f64) -> Vec<String> {
        let mut names: Vec<String> = plan
            .places
            .iter()
            .filter(|p| {
                p.access_nodes.iter().any(|&n| {
                    let node = &plan.nodes[n];
                    node.level == pose.level && pose.distance_to(node.x_m, node.y_m) <= radius_m
                })
            })
            .map(|p| p.name.clone())
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// Route nodes a servo detour leaving `location` may rejoin at: the nodes there and
    /// their neighbours, sorted. `None` off the graph (the earlier candidates still hold).
    pub fn rejoin_candidates(plan: &FloorPlan, location: &GraphLocation) -> Option<Vec<usize>> {
        let around: Vec<usize> = match *location {
            GraphLocation::Node { node } => vec![node],
            GraphLocation::Edge { edge, .. } => vec![plan.edge_start(edge), plan.edge_end(edge)],
            GraphLocation::OffGraph => return None,
        };
        let mut c = around.clone();
        for n in around {
            c.extend(
                plan.outgoing_walkable(n)
                    .into_iter()
                    .map(|e| plan.edge_end(e)),
            );
        }
        c.sort_unstable();
        c.dedup();
        Some(c)
    }

    /// The candidate nearest `pose` on its level (ties by id), else the nearest route
    /// node on that level.
    pub fn nearest_rejoin_node(
        plan: &FloorPlan,
        candidates: &[usize],
        pose: &Pose2,
    ) -> Option<usize> {
        candidates
            .iter()
            .copied()
            .filter(|&n| plan.nodes[n].level == pose.level)
            .min_by(|&a, &b| {
                let (na, nb) = (&plan.nodes[a], &plan.nodes[b]);
                pose.distance_to(na.x_m, na.y_m)
                    .total_cmp(&pose.distance_to(nb.x_m, nb.y_m))
                    .then(na.id.cmp(&nb.id))
            })
            .or_else(|| plan.nearest_route_node(pose.x_m, pose.y_m, pose.level))
    }
}
