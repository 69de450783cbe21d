//! A run written as MCAP (`--mcap FILE`), the file Foxglove opens and `ros2 bag` plays:
//! every channel a ROS 2 topic with its `ros2msg` schema and CDR messages
//! (`crate::ros_msgs`), stamped with the run's clock (simulated, replayed or the robot's).
//!
//! What goes in comes from the mission's own streams (its world calls, belief samples,
//! events and tree ticks, the sinks of `signnav::mission::Mission`) and from the floor
//! plan, so a simulated mission, its replay and a robot's mission write the same channels
//! (docs/FORMATS.md section 10). `McapRun` owns the file and what it remembers between
//! calls: the last odometry, the openings its handles refer to, the map-from-odometry the
//! belief gives, the boards read so far. The file is streamed: a chunk is closed at least
//! every `FLUSH_EVERY_S` of run time, so a killed run leaves a file readable up to its last
//! chunk (`mcap recover` rebuilds its index); a finished or stopped run gets its summary.

mod markers;

use crate::bt::TickLogEntry;
use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use crate::mission::report::{BeliefSample, MissionEvent};
use crate::mission::{MissionOutcome, RecordedCall};
use crate::ros_msgs::{
    self as msg, Header, LaserScan, MarkerArray, Odometry, PoseStamped, StringMessage, TfMessage,
    Time, TransformStamped,
};
use crate::sim::corridors::CorridorSpace;
use crate::world::{MotionCommand, Opening, WorldRequest, WorldResponse};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

/// Run time between closed chunks, seconds: what a killed run can lose at most.
pub const FLUSH_EVERY_S: f64 = 10.0;
/// The simulated laser: rays over the full circle and their reach (a common 2D lidar).
const SCAN_RAYS: usize = 360;
const SCAN_RANGE_M: f32 = 20.0;
/// Height between floors where levels are drawn one above the other.
pub const LEVEL_HEIGHT_M: f64 = 4.0;
/// The most messages one file takes (a week of a 10 Hz robot on every channel is far
/// less): past it the run goes on and the file says where it stopped.
pub const MAX_MESSAGES: u64 = 50_000_000;

/// The channels, in the order they are declared: (topic, message type).
pub const CHANNELS: &[(&str, &str)] = &[
    (TF, "tf2_msgs/TFMessage"),
    (ODOM, "nav_msgs/Odometry"),
    (SCAN, "sensor_msgs/LaserScan"),
    (TRUTH, "geometry_msgs/PoseStamped"),
    (BELIEF, "geometry_msgs/PoseStamped"),
    (GOAL, "geometry_msgs/PoseStamped"),
    (FLOOR_PLAN, "visualization_msgs/MarkerArray"),
    (BOARDS, "visualization_msgs/MarkerArray"),
    (TOPO_MAP, "visualization_msgs/MarkerArray"),
    (EVENTS, "std_msgs/String"),
    (TREE, "std_msgs/String"),
    (REPORT, "std_msgs/String"),
];
pub const TF: &str = "/tf";
pub const ODOM: &str = "/odom";
pub const SCAN: &str = "/scan";
pub const TRUTH: &str = "/signnav/ground_truth";
pub const BELIEF: &str = "/signnav/belief";
pub const GOAL: &str = "/signnav/goal";
pub const FLOOR_PLAN: &str = "/signnav/floor_plan";
pub const BOARDS: &str = "/signnav/boards";
pub const TOPO_MAP: &str = "/signnav/topo_map";
pub const EVENTS: &str = "/signnav/events";
pub const TREE: &str = "/signnav/tree";
pub const REPORT: &str = "/signnav/report";

#[derive(Debug, thiserror::Error)]
pub enum McapError {
    #[error("creating {path}: {source}")]
    Create {
        path: String,
        source: std::io::Error,
    },
    #[error("writing MCAP: {0}")]
    Write(#[from] ::mcap::McapError),
    #[error("encoding a {topic} message as CDR: {source}")]
    Encode {
        topic: &'static str,
        source: cdr_encoding::Error,
    },
}

/// What a run's MCAP is asked to hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McapOptions {
    /// A scan every this many ticks (1: every tick, 10 Hz); 0 for none.
    pub scan_every_ticks: u64,
}

impl Default for McapOptions {
    fn default() -> Self {
        McapOptions {
            scan_every_ticks: 1,
        }
    }
}

/// One run's MCAP file, fed as the run goes.
pub struct McapRun {
    writer: ::mcap::Writer<BufWriter<std::fs::File>>,
    channels: BTreeMap<&'static str, u16>,
    counts: BTreeMap<&'static str, u64>,
    sequence: u32,
    dt_s: f64,
    options: McapOptions,
    plan: Arc<FloorPlan>,
    /// The plan's corridors, ray-cast for the scan where the world gives a true pose.
    corridors: CorridorSpace,
    odometry: Option<Pose2>,
    /// Openings of the last `Localized`, by handle: where a `TakeOpening` heads.
    openings: Vec<Opening>,
    /// map_from_odom from the belief's best hypothesis: (yaw, x, y, z).
    map_from_odom: Option<(f64, f64, f64, f64)>,
    goal: Option<MotionCommand>,
    boards: markers::BoardsRead,
    last_flush_s: f64,
    full: bool,
    /// Whether the world streams its drivers' odometry and truth every tick (a simulated
    /// robot); otherwise (a replay) they come from the mission's own calls.
    drivers: bool,
    /// The tick of the last truth written.
    truth_tick: Option<u64>,
}

impl McapRun {
    /// Creates `path` and writes the schemas, channels and the floor plan's markers.
    pub fn create(
        path: &Path,
        plan: Arc<FloorPlan>,
        dt_s: f64,
        options: McapOptions,
    ) -> Result<McapRun, McapError> {
        let file = std::fs::File::create(path).map_err(|source| McapError::Create {
            path: path.display().to_string(),
            source,
        })?;
        let mut writer = ::mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("signnav ", env!("CARGO_PKG_VERSION")))
            .compression(Some(::mcap::Compression::Zstd))
            .create(BufWriter::new(file))?;
        let mut channels = BTreeMap::new();
        let mut schemas = BTreeMap::new();
        for &(topic, ty) in CHANNELS {
            let schema = match schemas.get(ty) {
                Some(&id) => id,
                None => {
                    let text = msg::schemas::ros2msg(ty).unwrap_or_default();
                    let id = writer.add_schema(ty, "ros2msg", text.as_bytes())?;
                    schemas.insert(ty, id);
                    id
                }
            };
            let id = writer.add_channel(schema, topic, "cdr", &BTreeMap::new())?;
            channels.insert(topic, id);
        }
        let corridors =
            CorridorSpace::from_plan(&plan, crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M);
        let mut run = McapRun {
            writer,
            channels,
            counts: BTreeMap::new(),
            sequence: 0,
            dt_s: if dt_s.is_finite() && dt_s > 0.0 {
                dt_s
            } else {
                0.1
            },
            options,
            plan,
            corridors,
            odometry: None,
            openings: Vec::new(),
            map_from_odom: None,
            goal: None,
            boards: markers::BoardsRead::default(),
            last_flush_s: 0.0,
            full: false,
            drivers: false,
            truth_tick: None,
        };
        let floor_plan = markers::floor_plan(&run.plan, stamp(0.0));
        run.write(FLOOR_PLAN, 0.0, &floor_plan)?;
        Ok(run)
    }

    /// Messages written per topic so far.
    pub fn counts(&self) -> &BTreeMap<&'static str, u64> {
        &self.counts
    }

    fn write<T: Serialize>(
        &mut self,
        topic: &'static str,
        t_s: f64,
        message: &T,
    ) -> Result<(), McapError> {
        if self.full {
            return Ok(());
        }
        if u64::from(self.sequence) >= MAX_MESSAGES.min(u64::from(u32::MAX)) {
            self.full = true;
            tracing::warn!(
                "the MCAP file holds {MAX_MESSAGES} messages: the rest of the run is left out"
            );
            return Ok(());
        }
        let Some(&channel_id) = self.channels.get(topic) else {
            return Ok(());
        };
        let data = msg::to_cdr(message).map_err(|source| McapError::Encode { topic, source })?;
        let time_ns = nanoseconds(t_s);
        self.writer.write_to_known_channel(
            &::mcap::records::MessageHeader {
                channel_id,
                sequence: self.sequence,
                log_time: time_ns,
                publish_time: time_ns,
            },
            &data,
        )?;
        self.sequence += 1;
        *self.counts.entry(topic).or_default() += 1;
        if t_s - self.last_flush_s >= FLUSH_EVERY_S {
            self.writer.flush()?;
            self.last_flush_s = t_s;
        }
        Ok(())
    }

    /// One world call of the mission, as it was made.
    pub fn call(&mut self, call: &RecordedCall) -> Result<(), McapError> {
        let t_s = call.tick as f64 * self.dt_s;
        match (&call.request, &call.response) {
            (
                _,
                WorldResponse::Localized {
                    odometry, openings, ..
                },
            ) => {
                if !openings.is_empty() {
                    self.openings = openings.clone();
                }
                if !self.drivers {
                    self.odometry = Some(*odometry);
                    self.write_odometry(t_s, *odometry)?;
                }
            }
            (WorldRequest::Drive { command, .. }, _) if self.goal.as_ref() != Some(command) => {
                self.goal = Some(command.clone());
                if let Some(goal) = self.goal_pose(command) {
                    self.write(GOAL, t_s, &pose_stamped("odom", t_s, goal))?;
                }
            }
            (WorldRequest::Stop, _) => self.goal = None,
            (WorldRequest::Sightings, WorldResponse::Sightings { signs }) => {
                self.boards.seen(signs);
            }
            (WorldRequest::ReadSign { track_id }, WorldResponse::Reading { result }) => {
                if let Some(array) = self.boards.read(*track_id, result, stamp(t_s)) {
                    self.write(BOARDS, t_s, &array)?;
                }
            }
            (
                _,
                WorldResponse::GroundTruth {
                    pose: Some(truth), ..
                },
            ) if !self.drivers => {
                self.truth(call.tick, t_s, *truth)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// What the robot's drivers published at the end of a tick (a simulated robot): the
    /// odometry with its tf, and the truth with the scan a laser would take there.
    pub fn drivers(
        &mut self,
        t_s: f64,
        odometry: Pose2,
        truth: Option<Pose2>,
    ) -> Result<(), McapError> {
        self.drivers = true;
        self.odometry = Some(odometry);
        self.write_odometry(t_s, odometry)?;
        if let Some(truth) = truth {
            let tick = (t_s / self.dt_s).round() as u64;
            self.truth(tick, t_s, truth)?;
        }
        Ok(())
    }

    fn truth(&mut self, tick: u64, t_s: f64, truth: Pose2) -> Result<(), McapError> {
        // A mission may ask for the truth twice in a tick (at its start and its end).
        if self.truth_tick.replace(tick) == Some(tick) {
            return Ok(());
        }
        self.write(TRUTH, t_s, &pose_stamped("map", t_s, level_pose(truth)))?;
        let every = self.options.scan_every_ticks;
        if every > 0 && tick % every == 0 {
            let scan = self.scan(t_s, truth);
            self.write(SCAN, t_s, &scan)?;
        }
        Ok(())
    }

    /// The belief's best hypothesis: map -> odom from here on, and the pose it puts the
    /// robot at.
    pub fn belief(&mut self, sample: &BeliefSample) -> Result<(), McapError> {
        let Some(node) = self
            .plan
            .node_index(sample.top_node)
            .map(|n| &self.plan.nodes[n])
        else {
            return Ok(());
        };
        let (node_x, node_y) = (node.x_m, node.y_m);
        let yaw = sample.yaw_deg.to_radians();
        let odometry = self.odometry.unwrap_or(Pose2 {
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            level: 0,
        });
        let (s, c) = yaw.sin_cos();
        let x = node_x - (c * odometry.x_m - s * odometry.y_m);
        let y = node_y - (s * odometry.x_m + c * odometry.y_m);
        let z = (node.level - odometry.level) as f64 * LEVEL_HEIGHT_M;
        self.map_from_odom = Some((yaw, x, y, z));
        let best = Pose2 {
            x_m: node_x,
            y_m: node_y,
            heading_rad: yaw + odometry.heading_rad,
            level: node.level,
        };
        self.write(
            BELIEF,
            sample.t_s,
            &pose_stamped("map", sample.t_s, level_pose(best)),
        )
    }

    /// A mission event, as JSON.
    pub fn event(&mut self, event: &MissionEvent) -> Result<(), McapError> {
        self.write_json(EVENTS, event.t_s, event)
    }

    /// A tick of the tree, as JSON.
    pub fn tick(&mut self, entry: &TickLogEntry) -> Result<(), McapError> {
        self.write_json(TREE, entry.t_s, entry)
    }

    /// The end of the run: the robot's own map, the report, and the file's summary.
    pub fn finish(
        mut self,
        outcome: &MissionOutcome,
    ) -> Result<BTreeMap<&'static str, u64>, McapError> {
        let t_s = outcome.report.sim_time_s;
        let topo = markers::topo_map(&outcome.topomap, stamp(t_s));
        self.write(TOPO_MAP, t_s, &topo)?;
        self.write_json(REPORT, t_s, &outcome.report)?;
        self.writer.finish()?;
        Ok(self.counts)
    }

    fn write_json<T: Serialize>(
        &mut self,
        topic: &'static str,
        t_s: f64,
        value: &T,
    ) -> Result<(), McapError> {
        let data = serde_json::to_string(value).unwrap_or_default();
        self.write(topic, t_s, &StringMessage { data })
    }

    fn write_odometry(&mut self, t_s: f64, odometry: Pose2) -> Result<(), McapError> {
        let header = Header {
            stamp: stamp(t_s),
            frame_id: "odom".into(),
        };
        let pose = level_pose(odometry);
        self.write(
            ODOM,
            t_s,
            &Odometry {
                header: header.clone(),
                child_frame_id: "base_link".into(),
                pose: msg::PoseWithCovariance {
                    pose,
                    covariance: [0.0; 36],
                },
                twist: msg::TwistWithCovariance {
                    twist: msg::Twist::default(),
                    covariance: [0.0; 36],
                },
            },
        )?;
        let mut transforms = vec![TransformStamped {
            header,
            child_frame_id: "base_link".into(),
            transform: msg::Transform {
                translation: pose.position,
                rotation: pose.orientation,
            },
        }];
        if let Some((yaw, x, y, z)) = self.map_from_odom {
            transforms.push(TransformStamped {
                header: Header {
                    stamp: stamp(t_s),
                    frame_id: "map".into(),
                },
                child_frame_id: "odom".into(),
                transform: msg::Transform {
                    translation: msg::Vector3 { x, y, z },
                    rotation: msg::Quaternion::from_yaw(yaw),
                },
            });
        }
        self.write(TF, t_s, &TfMessage { transforms })
    }

    /// Where a motion command heads, odometry frame: a servo viewpoint, or a few metres
    /// down the opening taken (as far as the belief expects the next junction).
    fn goal_pose(&self, command: &MotionCommand) -> Option<msg::Pose> {
        let here = self.odometry?;
        let pose = match command {
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => Pose2 {
                x_m: *x_m,
                y_m: *y_m,
                heading_rad: *heading_rad,
                level: here.level,
            },
            MotionCommand::TakeOpening { opening, expect_m } => {
                let seen = self.openings.iter().find(|o| o.handle == *opening)?;
                let bearing = seen.bearing_deg?.to_radians();
                let ahead_m = expect_m
                    .filter(|m| m.is_finite() && *m > 0.0)
                    .unwrap_or(5.0);
                Pose2 {
                    x_m: here.x_m + ahead_m * bearing.cos(),
                    y_m: here.y_m + ahead_m * bearing.sin(),
                    heading_rad: bearing,
                    level: here.level,
                }
            }
            MotionCommand::Turn { heading_rad } => Pose2 {
                heading_rad: *heading_rad,
                ..here
            },
            MotionCommand::RejoinNearest => return None,
        };
        Some(level_pose(pose))
    }

    /// What a 2D laser on the robot would see: the plan's corridors ray-cast from the true
    /// pose, in the robot's frame (x forward), counter-clockwise from straight behind.
    fn scan(&self, t_s: f64, truth: Pose2) -> LaserScan {
        let ranges = self.corridors.ray_cast(
            truth.level,
            truth.x_m,
            truth.y_m,
            truth.heading_rad,
            SCAN_RAYS,
            f64::from(SCAN_RANGE_M),
        );
        let increment = std::f32::consts::TAU / SCAN_RAYS as f32;
        LaserScan {
            header: Header {
                stamp: stamp(t_s),
                frame_id: "base_link".into(),
            },
            angle_min: -std::f32::consts::PI,
            angle_max: -std::f32::consts::PI + increment * (SCAN_RAYS - 1) as f32,
            angle_increment: increment,
            time_increment: 0.0,
            scan_time: self.dt_s as f32,
            range_min: 0.05,
            range_max: SCAN_RANGE_M,
            ranges,
            intensities: Vec::new(),
        }
    }
}

/// Run time as a ROS stamp (a simulated run starts at 0).
fn stamp(t_s: f64) -> Time {
    Time::from_secs_f64(t_s.max(0.0))
}

fn nanoseconds(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).min(u64::MAX as f64) as u64
    } else {
        0
    }
}

/// A pose with its level drawn `LEVEL_HEIGHT_M` apart.
fn level_pose(p: Pose2) -> msg::Pose {
    msg::Pose {
        position: msg::Vector3 {
            x: p.x_m,
            y: p.y_m,
            z: p.level as f64 * LEVEL_HEIGHT_M,
        },
        orientation: msg::Quaternion::from_yaw(p.heading_rad),
    }
}

fn pose_stamped(frame: &str, t_s: f64, pose: msg::Pose) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: stamp(t_s),
            frame_id: frame.into(),
        },
        pose,
    }
}

/// An array that replaces what its topic showed before (Foxglove and RViz keep markers
/// by namespace and id until told otherwise).
fn replacing(stamp: Time, frame: &str, mut markers: Vec<msg::Marker>) -> MarkerArray {
    let mut all = vec![msg::Marker {
        header: Header {
            stamp,
            frame_id: frame.into(),
        },
        action: msg::Marker::DELETEALL,
        ..Default::default()
    }];
    all.append(&mut markers);
    MarkerArray { markers: all }
}
