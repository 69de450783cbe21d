//! A run written as MCAP (`--mcap FILE`), the file Foxglove opens and `ros2 bag` plays:
//! every channel a ROS 2 topic with its `ros2msg` schema and CDR messages
//! (`crate::ros_msgs`), stamped with the run's clock (simulated, replayed or the robot's).
//!
//! What goes in comes from the mission's own streams (its world calls, belief samples,
//! events and tree ticks, the sinks of `signnav::mission::Mission`) and from the floor
//! plan, so a simulated mission, its replay and a robot's mission write the same channels
//! (docs/FORMATS.md section 9). `McapRun` owns the file and what it remembers between
//! calls: the last odometry, the openings its handles refer to, the map-from-odometry the
//! belief gives, the boards read so far. The file is streamed: a chunk is closed at least
//! every `FLUSH_EVERY_S` of run time, so a killed run leaves a file readable up to its last
//! chunk (`mcap recover` rebuilds its index); a finished or stopped run gets its summary.

mod markers;
mod view;

pub use view::{Out, RunMessage, RunView};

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
    (TF_STATIC, "tf2_msgs/TFMessage"),
    (ODOM, "nav_msgs/Odometry"),
    (SCAN, "sensor_msgs/LaserScan"),
    (IMAGE, "sensor_msgs/Image"),
    (DEPTH, "sensor_msgs/Image"),
    (TRUTH, "geometry_msgs/PoseStamped"),
    (BELIEF, "geometry_msgs/PoseStamped"),
    (BELIEF_MASS, "visualization_msgs/MarkerArray"),
    (GOAL, "geometry_msgs/PoseStamped"),
    (FLOOR_PLAN, "visualization_msgs/MarkerArray"),
    (BOARDS, "visualization_msgs/MarkerArray"),
    (TOPO_MAP, "visualization_msgs/MarkerArray"),
    (EVENTS, "std_msgs/String"),
    (TREE, "std_msgs/String"),
    (REPORT, "std_msgs/String"),
];
pub const TF: &str = "/tf";
pub const TF_STATIC: &str = "/tf_static";
pub const IMAGE: &str = "/camera/image_raw";
pub const DEPTH: &str = "/camera/depth/image_raw";
pub const ODOM: &str = "/odom";
pub const SCAN: &str = "/scan";
pub const TRUTH: &str = "/signnav/ground_truth";
pub const BELIEF: &str = "/signnav/belief";
pub const BELIEF_MASS: &str = "/signnav/belief_mass";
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
    /// A scan every this many ticks (1: every tick, 10 Hz); 0 for none. On a robot, every
    /// this many of its scans.
    pub scan_every_ticks: u64,
    /// On a robot, every this many of its camera frames; 0 for none.
    pub image_every_frames: u64,
}

impl Default for McapOptions {
    fn default() -> Self {
        McapOptions {
            scan_every_ticks: 1,
            image_every_frames: 10,
        }
    }
}

/// One run's MCAP file, fed as the run goes.
pub struct McapRun {
    writer: ::mcap::Writer<BufWriter<std::fs::File>>,
    channels: BTreeMap<&'static str, u16>,
    counts: BTreeMap<&'static str, u64>,
    sequence: u32,
    view: RunView,
    last_flush_s: f64,
    full: bool,
    /// When the file was created: a robot's sensor messages are logged at the time since.
    created: std::time::Instant,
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
        let mut run = McapRun {
            writer,
            channels,
            counts: BTreeMap::new(),
            sequence: 0,
            view: RunView::new(plan, dt_s, options),
            last_flush_s: 0.0,
            full: false,
            created: std::time::Instant::now(),
        };
        let plan_markers = run.view.floor_plan(0.0);
        run.write(vec![plan_markers])?;
        Ok(run)
    }

    /// Says what the run is: a `signnav` metadata record (`fields`: goal, map, strategy,
    /// ...) and the tree it ran as attachments, BehaviorTree.CPP XML (`tree.xml`, for
    /// Groot) and signnav's JSON (`tree.json`).
    pub fn describe(
        &mut self,
        fields: BTreeMap<String, String>,
        tree: &crate::bt::Behavior<crate::bt::Action>,
    ) -> Result<(), McapError> {
        self.writer.write_metadata(&::mcap::records::Metadata {
            name: "signnav".into(),
            metadata: fields,
        })?;
        let json = serde_json::to_string_pretty(tree).unwrap_or_default();
        for (name, media_type, data) in [
            (
                "tree.xml",
                "application/xml",
                crate::tree_xml::to_btcpp_xml(tree),
            ),
            ("tree.json", "application/json", json),
        ] {
            self.writer.attach(&::mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.into(),
                media_type: media_type.into(),
                data: std::borrow::Cow::Borrowed(data.as_bytes()),
            })?;
        }
        Ok(())
    }

    /// Messages written per topic so far.
    pub fn counts(&self) -> &BTreeMap<&'static str, u64> {
        &self.counts
    }

    fn write(&mut self, shown: Vec<Out>) -> Result<(), McapError> {
        for o in shown {
            self.write_one(&o)?;
        }
        Ok(())
    }

    fn write_one(&mut self, o: &Out) -> Result<(), McapError> {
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
        let Some(&channel_id) = self.channels.get(o.topic) else {
            return Ok(());
        };
        let topic = o.topic;
        let data = o
            .message
            .to_cdr()
            .map_err(|source| McapError::Encode { topic, source })?;
        let time_ns = nanoseconds(o.t_s);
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
        if o.t_s - self.last_flush_s >= FLUSH_EVERY_S {
            self.writer.flush()?;
            self.last_flush_s = o.t_s;
        }
        Ok(())
    }

    /// One world call of the mission, as it was made.
    pub fn call(&mut self, call: &RecordedCall) -> Result<(), McapError> {
        let shown = self.view.call(call);
        self.write(shown)
    }

    /// What a simulated robot's drivers published at the end of a tick.
    pub fn drivers(
        &mut self,
        t_s: f64,
        odometry: Pose2,
        truth: Option<Pose2>,
    ) -> Result<(), McapError> {
        let shown = self.view.drivers(t_s, odometry, truth);
        self.write(shown)
    }

    /// A robot's own odometry pose (odometry frame), at the time since the file began.
    pub fn robot_odometry(&mut self, pose: Pose2) -> Result<(), McapError> {
        let t_s = self.created.elapsed().as_secs_f64();
        let shown = self.view.robot_odometry(t_s, pose);
        self.write(shown)
    }

    /// A robot's own scan, re-stamped with the run's clock.
    pub fn robot_scan(&mut self, scan: &LaserScan) -> Result<(), McapError> {
        let t_s = self.created.elapsed().as_secs_f64();
        let shown = self.view.robot_scan(t_s, scan);
        self.write(shown)
    }

    /// A robot's own camera frame, re-stamped with the run's clock.
    pub fn robot_image(&mut self, image: &msg::Image) -> Result<(), McapError> {
        let t_s = self.created.elapsed().as_secs_f64();
        let shown = self.view.robot_image(t_s, image);
        self.write(shown)
    }

    /// A robot's own depth frame, re-stamped with the run's clock.
    pub fn robot_depth(&mut self, depth: &msg::Image) -> Result<(), McapError> {
        let t_s = self.created.elapsed().as_secs_f64();
        let shown = self.view.robot_depth(t_s, depth);
        self.write(shown)
    }

    /// A simulated camera's rendered frame and its depth (metres per pixel).
    pub fn camera_frame(
        &mut self,
        rgb: &image::RgbImage,
        depth_m: &[f32],
    ) -> Result<(), McapError> {
        let shown = self.view.camera_frame(rgb, depth_m);
        self.write(shown)
    }

    /// The belief's best hypothesis.
    pub fn belief(&mut self, sample: &BeliefSample) -> Result<(), McapError> {
        let shown = self.view.belief(sample);
        self.write(shown)
    }

    /// The belief's mass on every node at an update.
    pub fn belief_mass(
        &mut self,
        snapshot: &crate::mission::BeliefSnapshot,
    ) -> Result<(), McapError> {
        let shown = self.view.belief_mass(snapshot);
        self.write(shown)
    }

    /// A mission event.
    pub fn event(&mut self, event: &MissionEvent) -> Result<(), McapError> {
        let shown = self.view.event(event);
        self.write(shown)
    }

    /// A tick of the tree.
    pub fn tick(&mut self, entry: &TickLogEntry) -> Result<(), McapError> {
        let shown = self.view.tick(entry);
        self.write(shown)
    }

    /// The end of the run: the robot's own map, the report, and the file's summary.
    pub fn finish(
        mut self,
        outcome: &MissionOutcome,
    ) -> Result<BTreeMap<&'static str, u64>, McapError> {
        let shown = self.view.finish(outcome);
        self.write(shown)?;
        self.writer.finish()?;
        Ok(self.counts)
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
