//! [`RosWorld`]: the mission's [`World`] on a robot over ROS 2. The same tree and map that
//! run in the simulator drive the robot through it.
//!
//! - Sightings come from the camera stream: each new frame goes through the OCR trigger,
//!   boards are grown from its text lines, and each board's plane is fitted on the
//!   matching depth frame (same stamp) and placed with the odometry of that stamp.
//! - A board tracker gives boards stable ids: a plane within 1 m (odometry frame) of a
//!   tracked one, facing the same way, is that board. A new board takes the id of the
//!   floor-plan sign at its mapped position (within 1.5 m, facing within 60 degrees)
//!   when there is one, so readings and reports use the map's ids, else an id from
//!   1 000 000 up. Only pixel parsers (a VLM) can read boards that are on no map.
//! - Motion: edges and rejoins are `nav2_msgs/NavigateToPose` goals to the node's pose
//!   (odom frame by default, `map` with `GoalFrame::Map` for a robot whose Nav2 localizes
//!   in the floor plan's frame); servo moves are driven by `geometry_msgs/Twist` on the
//!   odometry. `Stop` (sent by the mission when a motion action is halted) cancels the
//!   goal in flight and zeroes the twist.
//! - Where the robot is on the route graph follows from the start node and the commands
//!   that completed (a goal that succeeded ends at its node), and the map pose from the
//!   start pose composed with odometry: `map_from_odom` is fixed at the first odometry
//!   message. Lifts and stairs need a robot interface ROS has no standard for: edges
//!   that change level are reported blocked.
//! - Ticks are paced to wall time: the mission asks for `GroundTruth` once per tick, and
//!   that call sleeps until `dt_s` has passed since the last one.
//!
//! Everything the robot reads is published: each parsed sign as `signloc_msgs/Sign` and as
//! JSON on `std_msgs/String`, each goal as `geometry_msgs/PoseStamped` (map frame).

use super::msgs::*;
use super::navigate::{goal_message, NavigateClient};
use super::{node, topic, RosError, RosOptions};
use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::geometry::{wrap_rad, Pose2};
use crate::perception::detect::{BoardGrouping, Detection};
use crate::perception::plane::{board_plane, cut_by_frame, DepthImage};
use crate::perception::trigger::SignTrigger;
use crate::sim::perception::{PerceptionModel, ViewGeometry};
use crate::world::on_plan::{OpeningHandles, PlanPosition};
use crate::world::{
    on_plan, MotionCommand, MotionStatus, Opening, SignReading, SignSighting, World, WorldRequest,
    WorldResponse,
};
use rand::SeedableRng;
use ros2_client::action::{GoalId, GoalStatusEnum};
use ros2_client::{Node, Publisher, QosProfile, RmwRequestId, Subscription};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Ids given to tracked boards that match no floor-plan sign start here.
pub const UNMAPPED_BOARD_ID_BASE: i64 = 1_000_000;

/// The frame NavigateToPose goals are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GoalFrame {
    /// The odometry frame (no localizer needed; what `signnav sim-robot` serves).
    Odom,
    /// The floor plan's frame, for a Nav2 stack localizing in a map aligned with it.
    Map,
}

#[derive(Clone, Debug)]
pub struct RosWorldSettings {
    pub image_topic: String,
    pub depth_topic: String,
    pub info_topic: String,
    pub odom_topic: String,
    pub scan_topic: String,
    pub cmd_vel_topic: String,
    pub action: String,
    pub sign_topic: String,
    pub sign_json_topic: String,
    pub goal_topic: String,
    pub belief_topic: String,
    pub events_topic: String,
    /// Route node index the robot starts at, and its heading in the map frame.
    pub start_node: usize,
    pub start_heading_rad: f64,
    pub goal_frame: GoalFrame,
    /// Camera height above the floor (the camera looks level along base_link's x).
    pub camera_height_m: f64,
    /// Top speed of the servo moves driven by Twist.
    pub servo_speed_mps: f64,
    /// Place plates are read within this distance of a place's node.
    pub plate_radius_m: f64,
    /// How long to wait for the first odometry and camera frame.
    pub sensor_timeout: Duration,
    /// Save each crop sent to the parser here.
    pub crops_dir: Option<PathBuf>,
    pub seed: u64,
}

impl RosWorldSettings {
    pub fn new(start_node: usize, start_heading_rad: f64) -> Self {
        RosWorldSettings {
            image_topic: "/camera/image_raw".into(),
            depth_topic: "/camera/depth/image_raw".into(),
            info_topic: "/camera/camera_info".into(),
            odom_topic: "/odom".into(),
            scan_topic: "/scan".into(),
            cmd_vel_topic: "/cmd_vel".into(),
            action: "/navigate_to_pose".into(),
            sign_topic: "/signnav/sign".into(),
            sign_json_topic: "/signnav/sign_json".into(),
            goal_topic: "/signnav/goal".into(),
            belief_topic: "/signnav/belief_pose".into(),
            events_topic: "/signnav/events".into(),
            start_node,
            start_heading_rad,
            goal_frame: GoalFrame::Odom,
            camera_height_m: 1.2,
            servo_speed_mps: 0.5,
            plate_radius_m: 1.0,
            sensor_timeout: Duration::from_secs(30),
            crops_dir: None,
            seed: 0,
        }
    }
}

/// What the bridge did, for the report.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RosWorldStats {
    pub frames_received: u64,
    pub frames_processed: u64,
    pub depth_frames_received: u64,
    pub frames_without_depth: u64,
    pub odometry_received: u64,
    pub scans_received: u64,
    /// Junctions whose openings were read from a laser scan taken there, and those that
    /// had none in time (the plan's edges at the assumed node stood in).
    pub openings_from_scan: u64,
    pub openings_from_plan: u64,
    pub trigger_fired: u64,
    pub boards_detected: u64,
    pub plane_fits_failed: u64,
    /// Planes that came out as floor or ceiling, dropped.
    pub boards_not_upright: u64,
    pub boards_tracked: u64,
    pub boards_on_floor_plan: u64,
    pub crops: u64,
    pub signs_published: u64,
    pub goals_sent: u64,
    pub goals_succeeded: u64,
    pub goals_failed: u64,
    pub goals_canceled: u64,
    /// NavigateToPose feedback messages received, and the last distance remaining.
    pub goal_feedback: u64,
    pub last_distance_remaining_m: Option<f64>,
    pub twists_sent: u64,
    pub trigger_ms_median: Option<f64>,
    /// Stamp to processing start, for frames the trigger ran on.
    pub frame_age_ms_median: Option<f64>,
}

/// A board the tracker follows, in the odometry frame.
#[derive(Clone, Debug)]
struct Track {
    id: i64,
    centroid_m: [f64; 3],
    normal: [f64; 3],
    observations: u32,
}

/// A NavigateToPose goal in flight.
#[derive(Clone, Debug)]
enum GoalPhase {
    /// Sent, no answer yet (resent with a new id when none comes).
    Requested {
        request: RmwRequestId,
        goal_id: GoalId,
        sent: Instant,
    },
    Executing {
        goal_id: GoalId,
        result_request: RmwRequestId,
        asked: Instant,
    },
}

#[derive(Clone, Debug)]
struct ActiveMotion {
    command: MotionCommand,
    /// The node a goal ends at (edges and rejoins).
    end_node: Option<usize>,
    /// `[x, y, yaw]` in the goal frame.
    goal: Option<[f64; 3]>,
    phase: Option<GoalPhase>,
    started: Instant,
    deadline: Instant,
}

/// One processed camera frame: what the tracker made of it.
struct ProcessedFrame {
    stamp_s: f64,
    rgb: image::RgbImage,
    boards: Vec<(Detection, i64)>,
}

pub struct RosWorld {
    plan: Arc<FloorPlan>,
    settings: RosWorldSettings,
    images: Subscription<Image>,
    depths: Subscription<Image>,
    infos: Subscription<CameraInfo>,
    odometry_in: Subscription<Odometry>,
    scans_in: Subscription<LaserScan>,
    twist_out: Publisher<Twist>,
    sign_out: Publisher<Sign>,
    sign_json_out: Publisher<String>,
    goal_out: Publisher<PoseStamped>,
    navigator: NavigateClient,
    trigger: SignTrigger,
    grouping: BoardGrouping,
    perception: Box<dyn PerceptionModel>,
    rng: rand_chacha::ChaCha8Rng,
    intrinsics: CameraIntrinsics,
    latest_image: Option<Image>,
    latest_scan: Option<LaserScan>,
    depth_frames: VecDeque<Image>,
    odometry_history: VecDeque<(f64, Pose2)>,
    odometry: Option<Pose2>,
    map_from_odom: Option<[f64; 3]>,
    level: i64,
    /// Where on the floor plan the bridge assumes the robot is (from `--start` and the
    /// goals that completed); never sent to the core, which gets only `Location`.
    location: PlanPosition,
    /// The openings shown at the assumed node (with their edges) and the corridor walked.
    handles: OpeningHandles,
    rejoin_candidates: Vec<usize>,
    tracks: Vec<Track>,
    processed: Option<ProcessedFrame>,
    sightings: Vec<SignSighting>,
    active: Option<ActiveMotion>,
    last_tick: Option<Instant>,
    dt_s: f64,
    stats: RosWorldStats,
    trigger_ms: Vec<f64>,
    frame_age_ms: Vec<f64>,
    /// Last: fields drop in order, and the readers and writers above must go before the
    /// node that owns their participant (RustDDS logs errors otherwise).
    node: Node,
    _context: ros2_client::Context,
}

impl RosWorld {
    /// Joins the ROS graph, subscribes and advertises, and waits (bounded by
    /// `sensor_timeout`) for the first odometry message and camera frame.
    pub fn connect(
        plan: Arc<FloorPlan>,
        options: &RosOptions,
        settings: RosWorldSettings,
        trigger: SignTrigger,
        perception: Box<dyn PerceptionModel>,
        dt_s: f64,
    ) -> Result<RosWorld, RosError> {
        if settings.start_node >= plan.nodes.len() || !plan.is_route_node(settings.start_node) {
            return Err(RosError::Setup(format!(
                "start node index {} is not a route node",
                settings.start_node
            )));
        }
        let context = options.context()?;
        let mut node = node(&context, "mission")?;
        let sensor_qos = options.sensor_qos();
        let reliable = QosProfile::publisher_default();
        let dds = |e: ros2_client::CreateError| RosError::Dds(e.to_string());
        let s = &settings;
        let images = node
            .create_subscription::<Image>(
                &topic(&node, &s.image_topic, "sensor_msgs", "Image", &sensor_qos)?,
                None,
            )
            .map_err(dds)?;
        let depths = node
            .create_subscription::<Image>(
                &topic(&node, &s.depth_topic, "sensor_msgs", "Image", &sensor_qos)?,
                None,
            )
            .map_err(dds)?;
        let infos = node
            .create_subscription::<CameraInfo>(
                &topic(
                    &node,
                    &s.info_topic,
                    "sensor_msgs",
                    "CameraInfo",
                    &sensor_qos,
                )?,
                None,
            )
            .map_err(dds)?;
        let odometry_in = node
            .create_subscription::<Odometry>(
                &topic(&node, &s.odom_topic, "nav_msgs", "Odometry", &reliable)?,
                None,
            )
            .map_err(dds)?;
        let scans_in = node
            .create_subscription::<LaserScan>(
                &topic(
                    &node,
                    &s.scan_topic,
                    "sensor_msgs",
                    "LaserScan",
                    &sensor_qos,
                )?,
                None,
            )
            .map_err(dds)?;
        let twist_out = node
            .create_publisher::<Twist>(
                &topic(&node, &s.cmd_vel_topic, "geometry_msgs", "Twist", &reliable)?,
                None,
            )
            .map_err(dds)?;
        let sign_out = node
            .create_publisher::<Sign>(
                &topic(&node, &s.sign_topic, "signloc_msgs", "Sign", &reliable)?,
                None,
            )
            .map_err(dds)?;
        let sign_json_out = node
            .create_publisher::<String>(
                &topic(&node, &s.sign_json_topic, "std_msgs", "String", &reliable)?,
                None,
            )
            .map_err(dds)?;
        let goal_out = node
            .create_publisher::<PoseStamped>(
                &topic(
                    &node,
                    &s.goal_topic,
                    "geometry_msgs",
                    "PoseStamped",
                    &reliable,
                )?,
                None,
            )
            .map_err(dds)?;
        let navigator = super::navigate::create_client(&mut node, &s.action)?;
        super::spawn_spinner(&mut node)?;
        let level = plan.nodes[settings.start_node].level;
        let seed = settings.seed;
        let mut world = RosWorld {
            location: PlanPosition::Node(settings.start_node),
            handles: OpeningHandles::default(),
            plan,
            settings,
            node,
            images,
            depths,
            infos,
            odometry_in,
            scans_in,
            twist_out,
            sign_out,
            sign_json_out,
            goal_out,
            navigator,
            trigger,
            grouping: BoardGrouping::default(),
            perception,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            intrinsics: CameraIntrinsics::default(),
            latest_image: None,
            latest_scan: None,
            depth_frames: VecDeque::new(),
            odometry_history: VecDeque::new(),
            odometry: None,
            map_from_odom: None,
            level,
            rejoin_candidates: Vec::new(),
            tracks: Vec::new(),
            processed: None,
            sightings: Vec::new(),
            active: None,
            last_tick: None,
            dt_s: dt_s.clamp(0.01, 1.0),
            stats: RosWorldStats::default(),
            trigger_ms: Vec::new(),
            frame_age_ms: Vec::new(),
            _context: context,
        };
        let waiting = Instant::now();
        while world.odometry.is_none() || world.latest_image.is_none() {
            world.drain_inputs();
            if waiting.elapsed() >= world.settings.sensor_timeout {
                let topic = if world.odometry.is_none() {
                    format!("odometry on {}", world.settings.odom_topic)
                } else {
                    format!("camera frame on {}", world.settings.image_topic)
                };
                let timeout_s = world.settings.sensor_timeout.as_secs_f64();
                // Torn down entity by entity, RustDDS logs an error for each reader and
                // writer once its event loop has stopped; the caller is about to report
                // this error and exit, so leave them to the process exit.
                std::mem::forget(world);
                return Err(RosError::Setup(format!(
                    "no {topic} within {timeout_s:.0} s (is the robot running, on \
                     ROS_DOMAIN_ID {}?)",
                    options.domain_id
                )));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(world)
    }

    /// A publisher of mission events as JSON on `std_msgs/String`.
    pub fn event_publisher(&mut self) -> Result<Publisher<String>, RosError> {
        let t = topic(
            &self.node,
            &self.settings.events_topic,
            "std_msgs",
            "String",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<String>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }

    /// A publisher of the belief's best pose (map frame).
    pub fn belief_publisher(&mut self) -> Result<Publisher<PoseStamped>, RosError> {
        let t = topic(
            &self.node,
            &self.settings.belief_topic,
            "geometry_msgs",
            "PoseStamped",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<PoseStamped>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }

    pub fn stats(&self) -> RosWorldStats {
        let mut s = self.stats.clone();
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            crate::bench::percentile(&v, 0.5)
        };
        s.trigger_ms_median = median(&self.trigger_ms);
        s.frame_age_ms_median = median(&self.frame_age_ms);
        s.boards_tracked = self.tracks.len() as u64;
        s
    }

    /// Stops the robot (cancels any goal, zero twist); called when the mission ends too.
    pub fn stop(&mut self) {
        if let Some(active) = self.active.take() {
            self.cancel_goal_of(&active);
        }
        self.send_twist(0.0, 0.0);
    }

    fn drain_inputs(&mut self) {
        loop {
            match self.images.take() {
                Ok(Some((image, _))) => {
                    self.stats.frames_received += 1;
                    self.latest_image = Some(image);
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("camera: {e:?}");
                    break;
                }
            }
        }
        while let Ok(Some((depth, _))) = self.depths.take() {
            self.stats.depth_frames_received += 1;
            self.depth_frames.push_back(depth);
            if self.depth_frames.len() > 8 {
                self.depth_frames.pop_front();
            }
        }
        while let Ok(Some((info, _))) = self.infos.take() {
            if info.k[0] > 0.0 && info.k[4] > 0.0 && info.width > 0 && info.height > 0 {
                self.intrinsics = CameraIntrinsics {
                    width_px: info.width,
                    height_px: info.height,
                    fx_px: info.k[0],
                    fy_px: info.k[4],
                    cx_px: info.k[2],
                    cy_px: info.k[5],
                };
            }
        }
        while let Ok(Some((scan, _))) = self.scans_in.take() {
            // A scan is bounded like every input: a driver's full circle at a tenth of a
            // degree is 3,600 rays.
            if scan.ranges.len() > MAX_SCAN_RAYS || !scan.angle_increment.is_finite() {
                tracing::warn!(
                    "laser scan with {} rays and increment {} skipped",
                    scan.ranges.len(),
                    scan.angle_increment
                );
                continue;
            }
            self.stats.scans_received += 1;
            self.latest_scan = Some(scan);
        }
        while let Ok(Some((odom, _))) = self.odometry_in.take() {
            let p = &odom.pose.pose;
            let pose = Pose2 {
                x_m: p.position.x,
                y_m: p.position.y,
                heading_rad: p.orientation.yaw_rad(),
                level: self.level,
            };
            if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.heading_rad.is_finite()) {
                continue;
            }
            self.stats.odometry_received += 1;
            if self.map_from_odom.is_none() {
                let start = &self.plan.nodes[self.settings.start_node];
                let yaw = self.settings.start_heading_rad - pose.heading_rad;
                let (c, s) = (yaw.cos(), yaw.sin());
                self.map_from_odom = Some([
                    start.x_m - (c * pose.x_m - s * pose.y_m),
                    start.y_m - (s * pose.x_m + c * pose.y_m),
                    yaw,
                ]);
            }
            self.odometry_history
                .push_back((odom.header.stamp.as_secs_f64(), pose));
            if self.odometry_history.len() > 64 {
                self.odometry_history.pop_front();
            }
            self.odometry = Some(pose);
        }
    }

    fn map_from_odom(&self) -> [f64; 3] {
        self.map_from_odom.unwrap_or([0.0, 0.0, 0.0])
    }

    /// The map-frame pose of an odometry-frame pose.
    fn to_map(&self, p: &Pose2) -> Pose2 {
        let [x_m, y_m, heading_rad] =
            crate::geometry::to_parent_frame(&self.map_from_odom(), [p.x_m, p.y_m, p.heading_rad]);
        Pose2 {
            x_m,
            y_m,
            heading_rad,
            level: p.level,
        }
    }

    /// The odometry-frame point of a map-frame point.
    fn to_odom(&self, x_m: f64, y_m: f64) -> [f64; 2] {
        let [x, y, _] = crate::geometry::to_child_frame(&self.map_from_odom(), [x_m, y_m, 0.0]);
        [x, y]
    }

    fn mapped_pose(&self) -> Option<Pose2> {
        self.odometry.map(|p| self.to_map(&p))
    }

    fn odometry_at(&self, stamp_s: f64) -> Option<Pose2> {
        self.odometry_history
            .iter()
            .min_by(|a, b| (a.0 - stamp_s).abs().total_cmp(&(b.0 - stamp_s).abs()))
            .filter(|(t, _)| (t - stamp_s).abs() <= 0.15)
            .map(|(_, p)| *p)
            .or(self.odometry)
    }

    fn depth_at(&self, stamp_s: f64) -> Option<DepthImage> {
        let depth = self
            .depth_frames
            .iter()
            .min_by(|a, b| {
                (a.header.stamp.as_secs_f64() - stamp_s)
                    .abs()
                    .total_cmp(&(b.header.stamp.as_secs_f64() - stamp_s).abs())
            })
            .filter(|d| (d.header.stamp.as_secs_f64() - stamp_s).abs() <= 0.06)?;
        depth_image(depth)
    }

    /// Runs the trigger, detection, plane fits and the tracker on the newest frame, if it
    /// is newer than the last one processed.
    fn process_newest_frame(&mut self) {
        self.drain_inputs();
        let Some(image) = self.latest_image.as_ref() else {
            return;
        };
        let stamp_s = image.header.stamp.as_secs_f64();
        if self
            .processed
            .as_ref()
            .is_some_and(|p| p.stamp_s >= stamp_s)
        {
            return;
        }
        let Some(rgb) = super::watch::to_rgb(image) else {
            tracing::warn!(
                "camera frame in encoding {:?} skipped (rgb8, bgr8 and mono8 are read)",
                image.encoding
            );
            self.processed = Some(ProcessedFrame {
                stamp_s,
                rgb: image::RgbImage::new(1, 1),
                boards: Vec::new(),
            });
            self.sightings.clear();
            return;
        };
        self.stats.frames_processed += 1;
        let age_ms = (super::sim_robot::wall_stamp().as_secs_f64() - stamp_s) * 1e3;
        self.frame_age_ms.push(age_ms);
        let decision = match self.trigger.decide(&rgb) {
            Ok(d) => d,
            Err(e) => {
                tracing::warn!("trigger: {e}");
                self.processed = Some(ProcessedFrame {
                    stamp_s,
                    rgb,
                    boards: Vec::new(),
                });
                self.sightings.clear();
                return;
            }
        };
        self.trigger_ms.push(decision.total_ms);
        let mut boards = Vec::new();
        let mut sightings = Vec::new();
        if decision.fire {
            self.stats.trigger_fired += 1;
            let detected = self.grouping.boards_from_lines(&rgb, &decision.lines);
            self.stats.boards_detected += detected.len() as u64;
            let robot = self.odometry_at(stamp_s);
            match (self.depth_at(stamp_s), robot) {
                (Some(depth), Some(robot)) => {
                    for (i, board) in detected.into_iter().enumerate() {
                        let seen = match board_plane(
                            board.bbox,
                            &depth,
                            &self.intrinsics,
                            &robot,
                            self.settings.camera_height_m,
                            self.settings.seed ^ i as u64,
                        ) {
                            Ok(seen) => seen,
                            Err(e) => {
                                tracing::debug!("board plane fit failed: {e}");
                                self.stats.plane_fits_failed += 1;
                                continue;
                            }
                        };
                        if !crate::perception::plane::is_upright(&seen.plane) {
                            self.stats.boards_not_upright += 1;
                            continue;
                        }
                        let id = self.track(&seen.plane);
                        if sightings.iter().any(|s: &SignSighting| s.track_id == id) {
                            continue;
                        }
                        boards.push((board, id));
                        sightings.push(SignSighting {
                            track_id: id,
                            distance_m: seen.distance_m,
                            view_angle_deg: seen.view_angle_deg,
                            plane: seen.plane,
                        });
                    }
                }
                _ => self.stats.frames_without_depth += 1,
            }
        }
        self.sightings = sightings;
        self.processed = Some(ProcessedFrame {
            stamp_s,
            rgb,
            boards,
        });
    }

    /// The id of the tracked board a plane belongs to (a new track when none is close).
    fn track(&mut self, plane: &crate::world::SignPlane) -> i64 {
        let c = plane.centroid_m;
        let close = self.tracks.iter_mut().find(|t| {
            let d = ((t.centroid_m[0] - c[0]).powi(2) + (t.centroid_m[1] - c[1]).powi(2)).sqrt();
            let facing = t.normal[0] * plane.normal[0] + t.normal[1] * plane.normal[1];
            d <= 1.0 && facing >= 0.5
        });
        if let Some(t) = close {
            // A running mean: later, closer views refine the position.
            t.observations += 1;
            let w = 1.0 / f64::from(t.observations);
            for (mean, new) in t.centroid_m.iter_mut().zip(c) {
                *mean += w * (new - *mean);
            }
            return t.id;
        }
        let mapped = self.to_map(&Pose2 {
            x_m: c[0],
            y_m: c[1],
            heading_rad: plane.normal[1].atan2(plane.normal[0]),
            level: self.level,
        });
        let on_plan = self
            .plan
            .signs
            .iter()
            .filter(|s| s.level == self.level)
            .filter(|s| {
                crate::geometry::bearing_difference_deg(
                    s.facing_deg,
                    mapped.heading_rad.to_degrees(),
                ) <= 60.0
            })
            .map(|s| (mapped.distance_to(s.x_m, s.y_m), s.id))
            .filter(|(d, _)| *d <= 1.5)
            .filter(|(_, id)| !self.tracks.iter().any(|t| t.id == *id))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, id)| id);
        let id = match on_plan {
            Some(id) => {
                self.stats.boards_on_floor_plan += 1;
                id
            }
            None => {
                UNMAPPED_BOARD_ID_BASE
                    + self
                        .tracks
                        .iter()
                        .filter(|t| t.id >= UNMAPPED_BOARD_ID_BASE)
                        .count() as i64
            }
        };
        self.tracks.push(Track {
            id,
            centroid_m: c,
            normal: plane.normal,
            observations: 1,
        });
        id
    }

    fn sightings_now(&mut self) -> Vec<SignSighting> {
        self.process_newest_frame();
        let fresh = self
            .processed
            .as_ref()
            .is_some_and(|p| super::sim_robot::wall_stamp().as_secs_f64() - p.stamp_s <= 2.0);
        if fresh {
            self.sightings.clone()
        } else {
            Vec::new()
        }
    }

    /// The corridors at the assumed node, with fresh handles once per arrival.
    fn openings(&mut self) -> Vec<Opening> {
        let PlanPosition::Node(node) = self.location else {
            return Vec::new();
        };
        if let Some(shown) = self.handles.shown_at(node) {
            return shown;
        }
        let edges = on_plan::openings(&self.plan, node, -self.map_from_odom()[2].to_degrees());
        let shown = match self.scan_from_here() {
            Some((read, heading_deg)) => {
                self.stats.openings_from_scan += 1;
                on_plan::pair_scan_ways(&edges, &read, heading_deg)
            }
            None => {
                if self.stats.openings_from_plan == 0 {
                    tracing::warn!(
                        "no laser scan on {} from the junction: its openings are the floor \
                         plan's edges at the assumed node",
                        self.settings.scan_topic
                    );
                }
                self.stats.openings_from_plan += 1;
                edges.into_iter().map(|(e, o)| (Some(e), o)).collect()
            }
        };
        self.handles.show(node, shown)
    }

    /// The ways out in a laser scan taken after this call (the robot stands at the
    /// junction), with the odometry heading it was taken at (degrees); `None` when no
    /// scan comes within [`SCAN_WAIT`] (at once on a robot that never sent one).
    fn scan_from_here(&mut self) -> Option<(crate::perception::scan::ScanReading, f64)> {
        let asked = super::sim_robot::wall_stamp().as_secs_f64();
        let waiting = Instant::now();
        loop {
            self.drain_inputs();
            let fresh = self
                .latest_scan
                .as_ref()
                .filter(|scan| scan.header.stamp.as_secs_f64() >= asked);
            if let Some(scan) = fresh {
                let stamp_s = scan.header.stamp.as_secs_f64();
                let view = crate::perception::scan::Scan {
                    angle_min_rad: f64::from(scan.angle_min),
                    angle_increment_rad: f64::from(scan.angle_increment),
                    range_min_m: f64::from(scan.range_min),
                    range_max_m: f64::from(scan.range_max),
                    ranges_m: &scan.ranges,
                };
                let read = crate::perception::scan::read_scan(&view, &Default::default());
                let heading_rad = self
                    .odometry_at(stamp_s)
                    .or(self.odometry)
                    .map(|p| p.heading_rad)?;
                return Some((read, heading_rad.to_degrees()));
            }
            if self.stats.scans_received == 0 || waiting.elapsed() > SCAN_WAIT {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn place_plates(&self) -> Vec<String> {
        self.mapped_pose().map_or_else(Vec::new, |pose| {
            on_plan::place_plates(&self.plan, &pose, self.settings.plate_radius_m)
        })
    }

    fn send_twist(&mut self, linear_mps: f64, angular_radps: f64) {
        let mut t = Twist::default();
        t.linear.x = linear_mps;
        t.angular.z = angular_radps;
        if self.twist_out.publish(t).is_ok() {
            self.stats.twists_sent += 1;
        }
    }

    fn publish_goal(&self, map_x_m: f64, map_y_m: f64, map_yaw_rad: f64) {
        let _ = self.goal_out.publish(PoseStamped {
            header: Header {
                stamp: super::sim_robot::wall_stamp(),
                frame_id: "map".into(),
            },
            pose: Pose {
                position: Vector3 {
                    x: map_x_m,
                    y: map_y_m,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(map_yaw_rad),
            },
        });
    }

    fn cancel_goal_of(&mut self, active: &ActiveMotion) {
        let goal_id = match &active.phase {
            Some(GoalPhase::Executing { goal_id, .. }) => *goal_id,
            Some(GoalPhase::Requested {
                request, goal_id, ..
            }) => {
                // The server may still accept it: wait (bounded) for the answer, so the
                // cancel cannot overtake the goal.
                let waiting = Instant::now();
                while waiting.elapsed() < Duration::from_secs(2) {
                    if let Ok(Some(_)) = self.navigator.receive_goal_response(*request) {
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                *goal_id
            }
            None => return,
        };
        match self.navigator.cancel_goal(goal_id) {
            Ok(_) => self.stats.goals_canceled += 1,
            Err(e) => tracing::warn!("cancelling the NavigateToPose goal: {e:?}"),
        }
    }

    /// Starts (or keeps driving) a NavigateToPose goal to route node `node`.
    fn drive_to_node(&mut self, command: &MotionCommand, node: usize) -> MotionStatus {
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            let n = &self.plan.nodes[node];
            if n.level != self.level {
                return MotionStatus::Blocked {
                    reason: format!(
                        "node {} is on level {} and the robot on level {}: lifts and stairs \
                         are not driven over ROS",
                        n.id, n.level, self.level
                    ),
                };
            }
            let heading_map = match self.mapped_pose() {
                Some(p) if p.distance_to(n.x_m, n.y_m) > 0.05 => {
                    (n.y_m - p.y_m).atan2(n.x_m - p.x_m)
                }
                Some(p) => p.heading_rad,
                None => 0.0,
            };
            let goal = match self.settings.goal_frame {
                GoalFrame::Map => [n.x_m, n.y_m, heading_map],
                GoalFrame::Odom => {
                    let [x, y] = self.to_odom(n.x_m, n.y_m);
                    [x, y, wrap_rad(heading_map - self.map_from_odom()[2])]
                }
            };
            let distance = self
                .mapped_pose()
                .map_or(0.0, |p| p.distance_to(n.x_m, n.y_m));
            self.publish_goal(n.x_m, n.y_m, heading_map);
            let now = Instant::now();
            self.active = Some(ActiveMotion {
                command: command.clone(),
                end_node: Some(node),
                goal: Some(goal),
                phase: None,
                started: now,
                deadline: now + Duration::from_secs_f64(distance / 0.2 + 30.0),
            });
        }
        self.poll_goal()
    }

    fn send_goal(&mut self, goal: [f64; 3]) -> Option<GoalPhase> {
        let frame = match self.settings.goal_frame {
            GoalFrame::Map => "map",
            GoalFrame::Odom => "odom",
        };
        match self.navigator.send_goal(goal_message(goal, frame)) {
            Ok((request, goal_id)) => {
                self.stats.goals_sent += 1;
                Some(GoalPhase::Requested {
                    request,
                    goal_id,
                    sent: Instant::now(),
                })
            }
            Err(e) => {
                tracing::warn!("sending a NavigateToPose goal: {e:?}");
                None
            }
        }
    }

    fn poll_goal(&mut self) -> MotionStatus {
        let Some(mut active) = self.active.take() else {
            return MotionStatus::Blocked {
                reason: "no goal".into(),
            };
        };
        if Instant::now() >= active.deadline {
            self.cancel_goal_of(&active);
            self.stats.goals_failed += 1;
            return MotionStatus::Blocked {
                reason: format!(
                    "NavigateToPose goal not reached within {:.0} s",
                    (active.deadline - active.started).as_secs_f64()
                ),
            };
        }
        let phase = match active.phase.take() {
            None => active.goal.and_then(|g| self.send_goal(g)),
            Some(GoalPhase::Requested {
                request,
                goal_id,
                sent,
            }) => match self.navigator.receive_goal_response(request) {
                Ok(Some(response)) if response.accepted => {
                    match self.navigator.request_result(goal_id) {
                        Ok(result_request) => Some(GoalPhase::Executing {
                            goal_id,
                            result_request,
                            asked: Instant::now(),
                        }),
                        Err(e) => {
                            tracing::warn!("asking for the goal result: {e:?}");
                            None
                        }
                    }
                }
                Ok(Some(_)) => {
                    self.stats.goals_failed += 1;
                    return MotionStatus::Blocked {
                        reason: "the NavigateToPose server rejected the goal".into(),
                    };
                }
                // Sent before the server was discovered, or lost: cancel it in case it
                // lands late, and send it again.
                _ if sent.elapsed() > Duration::from_secs(2) => {
                    let _ = self.navigator.cancel_goal(goal_id);
                    active.goal.and_then(|g| self.send_goal(g))
                }
                _ => Some(GoalPhase::Requested {
                    request,
                    goal_id,
                    sent,
                }),
            },
            Some(GoalPhase::Executing {
                goal_id,
                result_request,
                asked,
            }) => {
                while let Ok(Some(feedback)) = self.navigator.receive_feedback(goal_id) {
                    self.stats.goal_feedback += 1;
                    self.stats.last_distance_remaining_m =
                        Some(f64::from(feedback.distance_remaining));
                }
                match self.navigator.receive_result(result_request) {
                    Ok(Some((GoalStatusEnum::Succeeded, _))) => {
                        self.stats.goals_succeeded += 1;
                        if let Some(node) = active.end_node {
                            self.location = PlanPosition::Node(node);
                            self.handles.moved_on();
                        }
                        return MotionStatus::Done { used_s: 0.0 };
                    }
                    Ok(Some((status, result))) => {
                        self.stats.goals_failed += 1;
                        return MotionStatus::Blocked {
                            reason: format!(
                                "NavigateToPose ended {status:?} (error {} {:?})",
                                result.error_code, result.error_msg
                            ),
                        };
                    }
                    // A result request can be lost like any other: ask again now and then.
                    _ if asked.elapsed() > Duration::from_secs(5) => {
                        match self.navigator.request_result(goal_id) {
                            Ok(result_request) => Some(GoalPhase::Executing {
                                goal_id,
                                result_request,
                                asked: Instant::now(),
                            }),
                            Err(_) => Some(GoalPhase::Executing {
                                goal_id,
                                result_request,
                                asked,
                            }),
                        }
                    }
                    _ => Some(GoalPhase::Executing {
                        goal_id,
                        result_request,
                        asked,
                    }),
                }
            }
        };
        active.phase = phase;
        if let (MotionCommand::TakeOpening { .. }, Some(edge), Some(pose)) = (
            &active.command,
            self.handles.walking_edge(),
            self.mapped_pose(),
        ) {
            let start = &self.plan.nodes[self.plan.edge_start(edge)];
            self.location = PlanPosition::Edge {
                edge,
                along_m: pose.distance_to(start.x_m, start.y_m),
            };
        }
        self.active = Some(active);
        MotionStatus::Running
    }

    /// Drives to an odometry-frame pose with Twist commands on the odometry.
    fn servo_to(
        &mut self,
        command: &MotionCommand,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
    ) -> MotionStatus {
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            let around = self.location.around(&self.plan);
            if let Some(around) = around {
                self.rejoin_candidates = on_plan::rejoin_candidates(&self.plan, &around);
            }
            self.location = PlanPosition::OffGraph;
            self.handles.moved_on();
            let target_map = self.to_map(&Pose2 {
                x_m,
                y_m,
                heading_rad,
                level: self.level,
            });
            self.publish_goal(target_map.x_m, target_map.y_m, target_map.heading_rad);
            let distance = self.odometry.map_or(0.0, |p| p.distance_to(x_m, y_m));
            let now = Instant::now();
            self.active = Some(ActiveMotion {
                command: command.clone(),
                end_node: None,
                goal: None,
                phase: None,
                started: now,
                deadline: now
                    + Duration::from_secs_f64(
                        distance / self.settings.servo_speed_mps.max(0.05) * 3.0 + 20.0,
                    ),
            });
        }
        let Some(pose) = self.odometry else {
            return MotionStatus::Running;
        };
        if self
            .active
            .as_ref()
            .is_some_and(|a| Instant::now() >= a.deadline)
        {
            self.stop();
            return MotionStatus::Blocked {
                reason: "the servo move did not reach its viewpoint in time".into(),
            };
        }
        let (linear, angular, done) =
            servo_twist(&pose, x_m, y_m, heading_rad, self.settings.servo_speed_mps);
        if done {
            self.send_twist(0.0, 0.0);
            self.active = None;
            MotionStatus::Done { used_s: 0.0 }
        } else {
            self.send_twist(linear, angular);
            MotionStatus::Running
        }
    }

    fn drive(&mut self, command: &MotionCommand) -> MotionStatus {
        self.drain_inputs();
        match *command {
            MotionCommand::TakeOpening { opening } => {
                let edge = match self.handles.resolve(&self.location, opening) {
                    Ok(edge) => edge,
                    Err(reason) => return MotionStatus::Blocked { reason },
                };
                if !self.plan.edges.get(edge).is_some_and(|e| e.walkable) {
                    return MotionStatus::Blocked {
                        reason: format!("opening {opening} is not walkable"),
                    };
                }
                self.handles.walk(opening, edge);
                let end = self.plan.edge_end(edge);
                self.drive_to_node(command, end)
            }
            MotionCommand::RejoinNearest => {
                let nearest = self.mapped_pose().and_then(|p| {
                    on_plan::nearest_rejoin_node(&self.plan, &self.rejoin_candidates, &p)
                });
                match nearest {
                    Some(node) => self.drive_to_node(command, node),
                    None => MotionStatus::Blocked {
                        reason: "no route node on this level".into(),
                    },
                }
            }
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => self.servo_to(command, x_m, y_m, heading_rad),
        }
    }

    fn read_sign(&mut self, track_id: i64) -> Result<SignReading, String> {
        // A frame taken now, from the viewpoint (the robot has stopped there). One frame
        // is not enough: the trigger can miss the board in it, or the board can stand at
        // the frame's edge while the last turn settles, and a crop cut by the edge reads
        // as a different sign. So frames are taken until one shows the whole board.
        let asked = super::sim_robot::wall_stamp().as_secs_f64();
        let waiting = Instant::now();
        let mut why_not = "no camera frame came from the viewpoint".to_string();
        let mut frames_tried = 0u32;
        let [x1, y1, x2, y2] = loop {
            let seen_before = self.processed.as_ref().map(|p| p.stamp_s);
            self.process_newest_frame();
            if let Some(frame) = self.processed.as_ref() {
                let fresh = frame.stamp_s >= asked && Some(frame.stamp_s) != seen_before;
                if fresh {
                    frames_tried += 1;
                    match whole_board_box(frame, track_id) {
                        Ok(bbox) => break bbox,
                        Err(reason) => why_not = reason,
                    }
                }
            }
            if waiting.elapsed() > Duration::from_secs(VIEWPOINT_WAIT_S) {
                return Err(format!(
                    "{why_not} ({frames_tried} frames from the viewpoint in {VIEWPOINT_WAIT_S} s)"
                ));
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let Some(frame) = self.processed.as_ref() else {
            return Err("no camera frame".into());
        };
        let crop = image::imageops::crop_imm(&frame.rgb, x1, y1, x2 - x1, y2 - y1).to_image();
        self.stats.crops += 1;
        if let Some(dir) = &self.settings.crops_dir {
            let path = dir.join(format!("crop_{:03}_sign{track_id}.png", self.stats.crops));
            if let Err(e) = crop.save(&path) {
                tracing::warn!("cannot save {}: {e}", path.display());
            }
        }
        let view = self
            .sightings
            .iter()
            .find(|s| s.track_id == track_id)
            .map_or(
                ViewGeometry {
                    distance_m: 0.0,
                    view_angle_deg: 0.0,
                },
                |s| ViewGeometry {
                    distance_m: s.distance_m,
                    view_angle_deg: s.view_angle_deg,
                },
            );
        let plan = Arc::clone(&self.plan);
        let reading = match plan.signs.iter().find(|s| s.id == track_id) {
            Some(sign) => self
                .perception
                .read_crop(sign, view, &crop, &mut self.rng)?,
            None => self.perception.read_unmapped_crop(track_id, &crop)?,
        };
        self.publish_reading(&reading);
        Ok(reading)
    }

    fn publish_reading(&mut self, reading: &SignReading) {
        let header = Header {
            stamp: super::sim_robot::wall_stamp(),
            frame_id: "map".into(),
        };
        let plane = self
            .sightings
            .iter()
            .find(|s| s.track_id == reading.track_id)
            .map(|s| s.plane.clone());
        let json = serde_json::json!({
            "stamp": header.stamp.as_secs_f64(),
            "sign_id": reading.track_id,
            "cues": reading.cues,
            "errors": reading.errors,
            "plane_odom": plane,
            "robot_map": self.mapped_pose(),
        });
        let sign = Sign::from_reading(reading, &[], header);
        let ok = self.sign_out.publish(sign).is_ok();
        let ok_json = self.sign_json_out.publish(json.to_string()).is_ok();
        if ok && ok_json {
            self.stats.signs_published += 1;
        }
    }

    /// Sleeps until `dt_s` has passed since the last tick.
    fn pace(&mut self) {
        let period = Duration::from_secs_f64(self.dt_s);
        if let Some(last) = self.last_tick {
            let due = last + period;
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        self.last_tick = Some(Instant::now());
    }
}

impl World for RosWorld {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        match request {
            WorldRequest::Localize => {
                self.drain_inputs();
                match self.odometry {
                    // The core counts levels from the start (this bridge stays on one).
                    Some(odometry) => WorldResponse::Localized {
                        odometry: Pose2 {
                            level: odometry.level - self.level,
                            ..odometry
                        },
                        location: self.handles.location(&self.location),
                        openings: self.openings(),
                    },
                    None => WorldResponse::Unavailable {
                        reason: "no odometry".into(),
                    },
                }
            }
            WorldRequest::Sightings => WorldResponse::Sightings {
                signs: self.sightings_now(),
            },
            WorldRequest::PlacePlates => WorldResponse::PlacePlates {
                names: self.place_plates(),
            },
            WorldRequest::Drive { command, .. } => WorldResponse::Motion {
                status: self.drive(command),
            },
            WorldRequest::Stop => {
                self.stop();
                WorldResponse::Stopped
            }
            WorldRequest::ReadSign { track_id } => WorldResponse::Reading {
                result: self.read_sign(*track_id),
            },
            WorldRequest::GroundTruth => {
                self.pace();
                self.drain_inputs();
                WorldResponse::GroundTruth {
                    pose: self.mapped_pose(),
                    travelled_m: None,
                }
            }
        }
    }
}

/// Linear and angular speed towards an odometry-frame pose, and whether it is reached
/// (within 8 cm and 3 degrees). Turns on the spot while the target is well off the
/// heading, slows down near it (the odometry lags a frame behind).
pub fn servo_twist(
    pose: &Pose2,
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
    max_speed_mps: f64,
) -> (f64, f64, bool) {
    const TURN_GAIN: f64 = 1.5;
    const MAX_TURN_RADPS: f64 = 0.8;
    let (dx, dy) = (x_m - pose.x_m, y_m - pose.y_m);
    let distance = dx.hypot(dy);
    if distance > 0.08 {
        let error = wrap_rad(dy.atan2(dx) - pose.heading_rad);
        let angular = (TURN_GAIN * error).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS);
        let linear = if error.abs() > 0.35 {
            0.0
        } else {
            (0.8 * distance).min(max_speed_mps)
        };
        return (linear, angular, false);
    }
    let error = wrap_rad(heading_rad - pose.heading_rad);
    if error.abs() > 3f64.to_radians() {
        (
            0.0,
            (TURN_GAIN * error).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS),
            false,
        )
    } else {
        (0.0, 0.0, true)
    }
}

/// A depth image message (16UC1 millimetres or 32FC1 metres) as a [`DepthImage`].
pub fn depth_image(image: &Image) -> Option<DepthImage> {
    let (w, h) = (image.width as usize, image.height as usize);
    let step = image.step as usize;
    let big = image.is_bigendian != 0;
    match image.encoding.as_str() {
        "32FC1" => {
            let mut data = Vec::with_capacity(w * h);
            for y in 0..h {
                let row = image.data.get(y * step..y * step + w * 4)?;
                data.extend(row.chunks_exact(4).map(|b| {
                    let b = [b[0], b[1], b[2], b[3]];
                    if big {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    }
                }));
            }
            Some(DepthImage::Metres {
                width: image.width,
                height: image.height,
                data,
            })
        }
        "16UC1" | "mono16" => {
            let mut data = Vec::with_capacity(w * h);
            for y in 0..h {
                let row = image.data.get(y * step..y * step + w * 2)?;
                data.extend(row.chunks_exact(2).map(|b| {
                    if big {
                        u16::from_be_bytes([b[0], b[1]])
                    } else {
                        u16::from_le_bytes([b[0], b[1]])
                    }
                }));
            }
            Some(DepthImage::Millimetres {
                width: image.width,
                height: image.height,
                data,
            })
        }
        _ => None,
    }
}

/// Laser scans with more rays than this are refused.
const MAX_SCAN_RAYS: usize = 100_000;
/// How long a junction waits for a laser scan taken there.
const SCAN_WAIT: Duration = Duration::from_secs(2);

/// How long a read waits for a frame from the viewpoint that shows the whole board.
const VIEWPOINT_WAIT_S: u64 = 3;

/// The pixel box of board `track_id` in `frame`, when the board was detected there and
/// stands clear of the frame's edges (a crop cut by an edge loses lines of the sign).
fn whole_board_box(frame: &ProcessedFrame, track_id: i64) -> Result<[u32; 4], String> {
    let Some((board, _)) = frame.boards.iter().find(|(_, id)| *id == track_id) else {
        return Err(format!(
            "board {track_id} was not detected from the viewpoint"
        ));
    };
    let (w, h) = frame.rgb.dimensions();
    if cut_by_frame(board.bbox, w, h) != (false, false) {
        return Err(format!("board {track_id} is cut by the frame's edge"));
    }
    let [x1, y1, x2, y2] = board.bbox.map(|v| v.max(0.0) as u32);
    if x2 <= x1 + 4 || y2 <= y1 + 4 {
        return Err(format!("board {track_id}: the detected box is degenerate"));
    }
    Ok([x1, y1, x2, y2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, yaw_deg: f64) -> Pose2 {
        Pose2 {
            x_m: x,
            y_m: y,
            heading_rad: yaw_deg.to_radians(),
            level: 0,
        }
    }

    #[test]
    fn the_servo_turns_first_then_drives_then_turns_to_the_heading() {
        let (v, w, done) = servo_twist(&pose(0.0, 0.0, 0.0), 0.0, 2.0, 0.0, 0.5);
        assert!(
            !done && v == 0.0 && w > 0.0,
            "target to the left: turn left on the spot"
        );
        let (v, w, done) = servo_twist(&pose(0.0, 0.0, 90.0), 0.0, 2.0, 0.0, 0.5);
        assert!(!done && (v - 0.5).abs() < 1e-9 && w.abs() < 1e-9);
        let (v, w, done) = servo_twist(&pose(0.0, 1.99, 90.0), 0.0, 2.0, 0.0, 0.5);
        assert!(
            !done && v == 0.0 && w < 0.0,
            "there: turn right to face east"
        );
        let (_, _, done) = servo_twist(&pose(0.0, 1.99, 1.0), 0.0, 2.0, 0.0, 0.5);
        assert!(done);
    }

    /// Simulates the controller against a unicycle whose odometry lags a step behind.
    #[test]
    fn the_servo_converges_with_lagging_odometry() {
        let mut truth = pose(0.0, 0.0, 0.0);
        let mut seen = truth;
        let mut steps = 0;
        loop {
            let (v, w, done) = servo_twist(&seen, 2.0, -1.0, 120f64.to_radians(), 0.5);
            if done {
                break;
            }
            seen = truth;
            truth.heading_rad = wrap_rad(truth.heading_rad + w * 0.1);
            truth.x_m += v * 0.1 * truth.heading_rad.cos();
            truth.y_m += v * 0.1 * truth.heading_rad.sin();
            steps += 1;
            assert!(steps < 600, "no convergence: {truth:?}");
        }
        assert!(truth.distance_to(2.0, -1.0) < 0.15, "{truth:?}");
    }

    #[test]
    fn depth_messages_decode_in_both_encodings_and_bad_ones_are_refused() {
        let header = Header::default();
        let metres = Image {
            header: header.clone(),
            height: 1,
            width: 2,
            encoding: "32FC1".into(),
            is_bigendian: 0,
            step: 8,
            data: [1.5f32.to_le_bytes(), 0.0f32.to_le_bytes()].concat(),
        };
        let d = depth_image(&metres).unwrap();
        assert_eq!(d.depth_m(0, 0), Some(1.5));
        assert_eq!(d.depth_m(1, 0), None, "0 is no reading");
        let mm = Image {
            header: header.clone(),
            height: 1,
            width: 1,
            encoding: "16UC1".into(),
            is_bigendian: 1,
            step: 2,
            data: 2500u16.to_be_bytes().to_vec(),
        };
        assert_eq!(depth_image(&mm).unwrap().depth_m(0, 0), Some(2.5));
        let short = Image {
            data: vec![0; 3],
            ..metres.clone()
        };
        assert!(depth_image(&short).is_none(), "truncated data");
        let other = Image {
            encoding: "rgb8".into(),
            ..metres
        };
        assert!(depth_image(&other).is_none());
    }
}
