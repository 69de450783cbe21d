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
    /// Turn on the spot to a heading (odometry frame, radians), to look round: a door
    /// plate beside the robot is outside a forward camera's view until it turns. The
    /// robot stays where it is (at a junction, its openings stay valid).
    Turn { heading_rad: f64 },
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
            MotionCommand::Turn { heading_rad } => format!(
                "turn on the spot to heading {:.0} deg (odometry frame)",
                heading_rad.to_degrees()
            ),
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
