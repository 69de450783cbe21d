//! The boundary between the core (tree, map, navigation) and whatever moves the robot:
//! the simulator, a recording being replayed, or a real robot over ROS 2.
//!
//! The core talks to a world only through [`World::handle`] with a [`WorldRequest`], and
//! gets a [`WorldResponse`] back. Keeping the boundary one enum wide is what makes
//! recording and replay exact: a recording is the sequence of requests and responses,
//! and replaying serves the responses back in order.
//!
//! **The core never receives what a robot could not sense.** Nothing that crosses this
//! boundary is a floor-plan index: the robot knows whether it stands at a junction, the
//! corridors it sees leaving it (bearings in the odometry frame, with handles that are
//! only valid until it moves on), its odometry (which drifts), boards with the ids its
//! own tracker gave them, door-plate text as it read it, and the level changes it made
//! itself. Where on the floor plan all that is, is the belief's job
//! (`topomap::belief`). The one exception is [`WorldRequest::GroundTruth`], which the
//! core uses only to score a run, never to decide.

use crate::cue::Cue;
use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};

/// Where the robot is, as its own motion and sensors tell it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "on", rename_all = "snake_case")]
pub enum Location {
    /// Standing where corridors meet (a junction, a dead end, a door).
    Junction,
    /// In the corridor it entered through `opening`, `along_m` along it (odometer).
    Corridor { opening: u64, along_m: f64 },
    /// Off the corridors, on a servo detour.
    OffRoute,
}

/// A motion command. At most one is active at a time; a new one replaces the old.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MotionCommand {
    /// Take the opening with this handle (from the last `Localized` at this junction) and
    /// follow its corridor to the next junction; also resumes that corridor when the
    /// robot was stopped in it. Where it ends is the world's business.
    ///
    /// `expect_m` is how far along the core's belief expects the next junction (from the
    /// floor plan, once localized). A world that finds junctions with its own sensors (a
    /// robot following a corridor by laser) stops there if it has found none before: a
    /// door on the corridor's own line shows nothing in a scan. The simulator, which
    /// walks the plan's edges, ignores it.
    TakeOpening {
        opening: u64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        expect_m: Option<f64>,
    },
    /// Leave the corridor and drive straight to a pose (the servo viewpoint), given in
    /// the odometry frame.
    DriveToPose {
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
    },
    /// Drive straight back to the nearest junction around where the detour began.
    RejoinNearest,
}

/// A corridor leaving the junction the robot stands at, as its sensors see it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Handle for `TakeOpening`; valid until the robot leaves this junction.
    pub handle: u64,
    /// Bearing in the odometry frame, degrees; `None` for a lift or stairs shaft.
    pub bearing_deg: Option<f64>,
    /// Free width seen, metres (0 when the sensor gives none).
    #[serde(default)]
    pub width_m: f64,
    /// Levels the opening changes by (a lift or stairs going up 1 is `1`), 0 for a
    /// corridor on this level.
    #[serde(default)]
    pub level_change: i64,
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
    /// The way is closed (a shut door, no such opening): taking it again will not help.
    Blocked {
        reason: String,
    },
    /// The motion stopped without a way being known closed (a navigation goal aborted,
    /// the drive in an error state): it may work when tried again. The robot did not
    /// move for it.
    Aborted {
        reason: String,
    },
}

/// A sign's board as seen: its plane in the odometry frame, estimated from depth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignPlane {
    /// Board centre, metres, odometry frame (z up from the floor).
    pub centroid_m: [f64; 3],
    /// Unit normal of the board pointing out of its face (towards a reader).
    pub normal: [f64; 3],
    pub width_m: f64,
    pub height_m: f64,
}

/// A sign the camera sees now (it passed the trigger).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignSighting {
    /// The id the robot's board tracker gave this board: the same board keeps it while
    /// it is tracked, a board re-acquired later may get a new one. Not a floor-plan id.
    pub track_id: i64,
    pub distance_m: f64,
    /// Angle between the board's normal and the direction to the camera.
    pub view_angle_deg: f64,
    pub plane: SignPlane,
}

/// What a parser read off a sign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignReading {
    /// The tracker id of the board read.
    pub track_id: i64,
    pub cues: Vec<Cue>,
    /// Problems with this reading (unknown labels, empty answers...), kept, not dropped.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "request", rename_all = "snake_case")]
pub enum WorldRequest {
    /// Odometry pose (odometry frame; its `level` counts the level changes the robot
    /// made since it started), whether it is at a junction, and the corridors it sees
    /// leaving it.
    Localize,
    /// Signs the trigger fires on in the current camera frame.
    Sightings,
    /// Door-plate text the robot reads where it stands, as read (plates can be missed
    /// and misread).
    PlacePlates,
    /// Execute the command for `dt_s` seconds.
    Drive { command: MotionCommand, dt_s: f64 },
    /// Cancel all motion.
    Stop,
    /// Parse a sign from the current viewpoint.
    ReadSign { track_id: i64 },
    /// The true pose, where the world knows it (simulation), for scoring only.
    GroundTruth,
}

impl WorldRequest {
    /// The request in words, for messages (a replay's divergence).
    pub fn describe(&self) -> String {
        match self {
            WorldRequest::Localize => "where am I, and which corridors leave here".into(),
            WorldRequest::Sightings => "which signs are in view".into(),
            WorldRequest::PlacePlates => "read the door plates here".into(),
            WorldRequest::Drive { command, dt_s } => {
                format!("{} for {dt_s} s", command.describe())
            }
            WorldRequest::Stop => "stop all motion".into(),
            WorldRequest::ReadSign { track_id } => format!("read board {track_id}"),
            WorldRequest::GroundTruth => "the true pose (scoring)".into(),
        }
    }
}

impl MotionCommand {
    /// The command in words.
    pub fn describe(&self) -> String {
        match self {
            MotionCommand::TakeOpening {
                opening,
                expect_m: None,
            } => format!("take opening {opening}"),
            MotionCommand::TakeOpening {
                opening,
                expect_m: Some(m),
            } => format!("take opening {opening} (next junction expected {m:.1} m on)"),
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => format!(
                "drive to ({x_m:.2}, {y_m:.2}) m heading {:.0} deg (odometry frame)",
                heading_rad.to_degrees()
            ),
            MotionCommand::RejoinNearest => "drive back to the nearest junction".into(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "response", rename_all = "snake_case")]
pub enum WorldResponse {
    Localized {
        odometry: Pose2,
        location: Location,
        /// Corridors seen leaving the junction the robot is at (empty elsewhere).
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
        /// Metres travelled so far by the world's own count (a lift ride counts its
        /// cost), where the world knows it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        travelled_m: Option<f64>,
    },
    /// The world could not answer (a replay that ran out, a dropped connection).
    Unavailable {
        reason: String,
    },
}

/// Something the core can drive.
pub trait World {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse;

    /// The world's clock: called once at the end of every tick of `dt_s`. A world in real
    /// time (a robot) waits here until the tick's time has passed; simulated and replayed
    /// worlds run as fast as they can and return at once.
    fn end_tick(&mut self, _dt_s: f64) {}
}

/// What a world adapter that knows the floor plan (the simulator) works out from it. The
/// core never calls these, and the ROS bridge, which knows no plan, does not either.
pub mod on_plan {
    use super::{Location, Opening};
    use crate::floorplan::FloorPlan;
    use crate::geometry::Pose2;

    /// Where an adapter that knows the floor plan has the robot. Never sent to the core,
    /// which gets a [`Location`] without indices.
    #[derive(Clone, Debug, PartialEq)]
    pub enum PlanPosition {
        Node(usize),
        Edge { edge: usize, along_m: f64 },
        OffGraph,
    }

    impl PlanPosition {
        /// The route nodes around the robot (where a detour leaving from here may
        /// rejoin); `None` off the graph.
        pub fn around(&self, plan: &FloorPlan) -> Option<Vec<usize>> {
            match *self {
                PlanPosition::Node(node) => Some(vec![node]),
                PlanPosition::Edge { edge, .. } => {
                    Some(vec![plan.edge_start(edge), plan.edge_end(edge)])
                }
                PlanPosition::OffGraph => None,
            }
        }
    }

    /// An opening shown to the core with the edge it is (`None`: no way through).
    pub type ShownOpening = (Option<usize>, Opening);

    /// The adapter's side of opening handles: the openings it showed at a junction
    /// (each with its edge, `None` for one that is no way through), and the corridor
    /// being walked with the handle it was taken by. Handles come from one counter, in
    /// bearing order at each junction, so they say nothing about the plan's numbering,
    /// and a stale one is recognisably stale.
    #[derive(Clone, Debug)]
    pub struct OpeningHandles {
        shown: Option<(usize, Vec<ShownOpening>)>,
        walking: Option<(u64, usize)>,
        next_handle: u64,
    }

    impl Default for OpeningHandles {
        fn default() -> Self {
            OpeningHandles {
                shown: None,
                walking: None,
                next_handle: 1,
            }
        }
    }

    impl OpeningHandles {
        /// What was shown at `node`, if it was the last junction shown.
        pub fn shown_at(&self, node: usize) -> Option<Vec<Opening>> {
            self.shown
                .as_ref()
                .filter(|(at, _)| *at == node)
                .map(|(_, v)| v.iter().map(|(_, o)| o.clone()).collect())
        }

        /// Shows `openings` at `node`: sorts them by bearing and gives them handles.
        pub fn show(
            &mut self,
            node: usize,
            mut openings: Vec<(Option<usize>, Opening)>,
        ) -> Vec<Opening> {
            sort_by_bearing(&mut openings);
            for (_, o) in openings.iter_mut() {
                o.handle = self.next_handle;
                self.next_handle += 1;
            }
            let out = openings.iter().map(|(_, o)| o.clone()).collect();
            self.shown = Some((node, openings));
            out
        }

        /// The core's view of `position`.
        pub fn location(&self, position: &PlanPosition) -> Location {
            match (position, self.walking) {
                (PlanPosition::Node(_), _) => Location::Junction,
                (PlanPosition::Edge { along_m, .. }, Some((opening, _))) => Location::Corridor {
                    opening,
                    along_m: (along_m * 1000.0).round() / 1000.0,
                },
                _ => Location::OffRoute,
            }
        }

        /// The edge `TakeOpening { opening }` means from `position`, or why it means none.
        pub fn resolve(&self, position: &PlanPosition, opening: u64) -> Result<usize, String> {
            match (position, self.walking) {
                (PlanPosition::Edge { .. }, Some((handle, edge))) if handle == opening => Ok(edge),
                (PlanPosition::Node(node), _) => {
                    let shown = self
                        .shown
                        .as_ref()
                        .filter(|(at, _)| at == node)
                        .and_then(|(_, v)| v.iter().find(|(_, o)| o.handle == opening));
                    match shown {
                        Some((Some(edge), _)) => Ok(*edge),
                        Some((None, _)) => Err(format!(
                            "opening {opening} is no way through (a recess or a wall)"
                        )),
                        None => Err(format!(
                            "opening {opening} is not one seen at this junction"
                        )),
                    }
                }
                _ => Err(format!("the robot is not at opening {opening}")),
            }
        }

        /// The robot set off along `edge` through `opening`: the junction's handles are
        /// spent, that one stays valid for resuming the corridor.
        pub fn walk(&mut self, opening: u64, edge: usize) {
            self.walking = Some((opening, edge));
            self.shown = None;
        }

        /// The edge being walked, if any.
        pub fn walking_edge(&self) -> Option<usize> {
            self.walking.map(|(_, e)| e)
        }

        /// The robot reached a junction or left the corridors: every handle is spent.
        pub fn moved_on(&mut self) {
            self.walking = None;
            self.shown = None;
        }
    }

    /// Corridors leaving `node` with the walkable edge each one is, bearings turned by
    /// `odom_from_map_deg` into the odometry frame; handles are given by
    /// [`OpeningHandles::show`].
    pub fn openings(
        plan: &FloorPlan,
        node: usize,
        odom_from_map_deg: f64,
    ) -> Vec<(usize, Opening)> {
        let level = plan.nodes[node].level;
        let mut out: Vec<(usize, Opening)> = plan
            .outgoing_walkable(node)
            .into_iter()
            .map(|e| {
                (
                    e,
                    Opening {
                        handle: 0,
                        bearing_deg: plan
                            .edge_bearing_deg(e)
                            .map(|b| crate::geometry::wrap_deg(b + odom_from_map_deg)),
                        width_m: 2.0,
                        level_change: plan.nodes[plan.edge_end(e)].level - level,
                    },
                )
            })
            .collect();
        // In bearing order, so noise drawn per opening does not depend on the plan's
        // edge numbering.
        sort_by_bearing(&mut out);
        out
    }

    /// Ways in a scan pair with the plan's edge when their bearings are this close (the
    /// scan's bearing is the corridor mouth's middle, the edge's its first leg).
    const SCAN_EDGE_MATCH_DEG: f64 = 30.0;

    /// The ways a laser scan read (`read`, bearings from the robot's heading
    /// `odometry_heading_deg` in the odometry frame) as openings, each paired with the
    /// nearest true edge (`truth`, from [`openings`]) within [`SCAN_EDGE_MATCH_DEG`], so
    /// taking it drives that corridor. A way with no edge is a false one (taking it ends
    /// blocked); an edge with no way is missed (two edges leaving at one bearing show as
    /// one way). Lifts and stairs are not in a 2D scan: they stay the plan's shaft
    /// openings, as a robot sees the lift doors.
    pub fn pair_scan_ways(
        truth: &[(usize, Opening)],
        read: &crate::perception::scan::ScanReading,
        odometry_heading_deg: f64,
    ) -> Vec<ShownOpening> {
        let ways: Vec<Opening> = read
            .openings
            .iter()
            .map(|w| Opening {
                handle: 0,
                bearing_deg: Some(crate::geometry::wrap_deg(
                    w.bearing_deg + odometry_heading_deg,
                )),
                width_m: w.width_m,
                level_change: 0,
            })
            .collect();
        // Pair ways and edges nearest first, each at most once.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (w, way) in ways.iter().enumerate() {
            for (t, (_, o)) in truth.iter().enumerate() {
                if let (0, Some(a), Some(b)) = (o.level_change, way.bearing_deg, o.bearing_deg) {
                    let d = crate::geometry::bearing_difference_deg(a, b);
                    if d <= SCAN_EDGE_MATCH_DEG {
                        pairs.push((d, w, t));
                    }
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut edge_of_way: Vec<Option<usize>> = vec![None; ways.len()];
        let mut used = vec![false; truth.len()];
        for (_, w, t) in pairs {
            if edge_of_way[w].is_none() && !used[t] {
                edge_of_way[w] = Some(truth[t].0);
                used[t] = true;
            }
        }
        let mut out: Vec<ShownOpening> = edge_of_way.into_iter().zip(ways).collect();
        out.extend(
            truth
                .iter()
                .filter(|(_, o)| o.level_change != 0)
                .map(|(e, o)| (Some(*e), o.clone())),
        );
        out
    }

    /// Bearing order (shafts last, by level change), the order handles are given in.
    fn sort_by_bearing<T>(openings: &mut [(T, Opening)]) {
        openings.sort_by(|(_, a), (_, b)| {
            let key = |o: &Opening| (o.bearing_deg.is_none(), o.level_change);
            key(a).cmp(&key(b)).then(
                a.bearing_deg
                    .unwrap_or(0.0)
                    .total_cmp(&b.bearing_deg.unwrap_or(0.0)),
            )
        });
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

    /// Route nodes a servo detour may rejoin at: the nodes `around` and their
    /// neighbours, sorted.
    pub fn rejoin_candidates(plan: &FloorPlan, around: &[usize]) -> Vec<usize> {
        let mut c = around.to_vec();
        for &n in around {
            c.extend(
                plan.outgoing_walkable(n)
                    .into_iter()
                    .map(|e| plan.edge_end(e)),
            );
        }
        c.sort_unstable();
        c.dedup();
        c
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_described_in_words() {
        let drive = WorldRequest::Drive {
            command: MotionCommand::TakeOpening {
                opening: 3,
                expect_m: Some(12.04),
            },
            dt_s: 0.1,
        };
        assert_eq!(
            drive.describe(),
            "take opening 3 (next junction expected 12.0 m on) for 0.1 s"
        );
        assert_eq!(
            WorldRequest::ReadSign { track_id: 7 }.describe(),
            "read board 7"
        );
        for r in [
            WorldRequest::Localize,
            WorldRequest::Sightings,
            WorldRequest::PlacePlates,
            WorldRequest::Stop,
            WorldRequest::GroundTruth,
        ] {
            let words = r.describe();
            assert!(!words.contains('{') && !words.is_empty(), "{words}");
        }
    }

    #[test]
    fn take_opening_reads_with_and_without_the_expected_length() {
        // Recordings written before `expect_m` existed still load.
        let old: MotionCommand =
            serde_json::from_str(r#"{"kind":"take_opening","opening":3}"#).unwrap();
        assert_eq!(
            old,
            MotionCommand::TakeOpening {
                opening: 3,
                expect_m: None
            }
        );
        let new = MotionCommand::TakeOpening {
            opening: 3,
            expect_m: Some(12.5),
        };
        let text = serde_json::to_string(&new).unwrap();
        assert_eq!(serde_json::from_str::<MotionCommand>(&text).unwrap(), new);
        // Without one, nothing extra is written.
        assert_eq!(
            serde_json::to_string(&old).unwrap(),
            r#"{"kind":"take_opening","opening":3}"#
        );
    }
}
