//! [`RosWorld`]: the mission's [`World`] on a robot over ROS 2. The same tree and belief
//! that run in the simulator drive the robot through it, and it holds **no floor plan**:
//! it turns sensor streams into the sensor facts of the world boundary and motion
//! commands into robot commands. Where on the plan the robot is, is the core's belief's
//! job.
//!
//! - **Junctions and corridors** come from the laser scan (`sensor_msgs/LaserScan`): the
//!   ways out of the junction the robot stands at ([`perception::scan`]), and while it
//!   drives along one, when it has reached the next junction
//!   ([`perception::corridor_follow`]); see [`motion`].
//! - **Boards** come from the camera: each new frame goes through the OCR trigger,
//!   boards are grown from its text lines, each board's plane is fitted on the matching
//!   depth frame and placed with the odometry of that stamp, and a tracker in the
//!   odometry frame gives boards ids ([`boards`]). Crops are read from their pixels by
//!   the parser (a VLM, or a `vlm-replay` server keyed by image content).
//! - **Door plates** are small one-line boards read by the same OCR; the names of those
//!   seen within reach of where the robot stands are its plate readings.
//! - **Motion**: corridors are followed with `geometry_msgs/Twist` on the odometry, servo
//!   detours and the way back from them too (see [`motion`] for why not NavigateToPose).
//!   `Stop` zeroes the twist. Lifts and stairs need a robot interface ROS has no
//!   standard for: a scan shows none.
//! - **Time**: ticks are paced to wall time by [`World::end_tick`], the world's clock.
//!
//! Everything the robot reads is published: each parsed sign as `signloc_msgs/Sign` and as
//! JSON on `std_msgs/String`, each target as `geometry_msgs/PoseStamped` (odometry frame).
//!
//! [`perception::scan`]: crate::perception::scan
//! [`perception::corridor_follow`]: crate::perception::corridor_follow

mod best_views;
mod boards;
mod inputs;
mod motion;
mod publishing;
mod tick_cpu;

pub use crate::perception::board_watch::BoardTracker;
pub use crate::perception::board_watch::PLATE_MAX_HEIGHT_M;
pub use inputs::depth_image;
pub use motion::servo_twist;
pub use publishing::{MARKERS_TOPIC, PATH_TOPIC};

use super::msgs::*;
use super::{node, topic, RosError, RosOptions};
use crate::camera::CameraIntrinsics;
use crate::geometry::{Odom, Pose2, Transform};
use crate::perception::detect::BoardGrouping;
use crate::perception::trigger::SignTrigger;
use crate::sim::perception::PerceptionModel;
use crate::world::{World, WorldRequest, WorldResponse};
use ros2_client::{Node, Publisher, QosProfile, Subscription};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The frame of the odometry as the robot's driver sends it: the odometry frame until the
/// driver restarts and begins again at zero, after which `odometry_correction` maps it
/// back to where the robot was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverOdom;
impl crate::geometry::Frame for DriverOdom {}

#[derive(Clone, Debug)]
pub struct RosWorldSettings {
    pub image_topic: String,
    pub depth_topic: String,
    pub info_topic: String,
    pub odom_topic: String,
    pub scan_topic: String,
    pub cmd_vel_topic: String,
    pub sign_topic: String,
    pub sign_json_topic: String,
    pub goal_topic: String,
    pub belief_topic: String,
    pub events_topic: String,
    /// Camera height above the floor (the camera looks level along base_link's x).
    pub camera_height_m: f64,
    /// Top speed along corridors (Twist).
    pub corridor_speed_mps: f64,
    /// Top speed of the servo moves driven by Twist.
    pub servo_speed_mps: f64,
    /// Door plates seen within this of where the robot stands are read there.
    pub plate_radius_m: f64,
    /// How long to wait for the first odometry and camera frame.
    pub sensor_timeout: Duration,
    /// Save each crop sent to the parser here.
    pub crops_dir: Option<PathBuf>,
    pub seed: u64,
}

impl Default for RosWorldSettings {
    fn default() -> Self {
        RosWorldSettings {
            image_topic: "/camera/image_raw".into(),
            depth_topic: "/camera/depth/image_raw".into(),
            info_topic: "/camera/camera_info".into(),
            odom_topic: "/odom".into(),
            scan_topic: "/scan".into(),
            cmd_vel_topic: "/cmd_vel".into(),
            sign_topic: "/signnav/sign".into(),
            sign_json_topic: "/signnav/sign_json".into(),
            goal_topic: "/signnav/goal".into(),
            belief_topic: "/signnav/belief_pose".into(),
            events_topic: "/signnav/events".into(),
            camera_height_m: 1.2,
            corridor_speed_mps: 0.8,
            servo_speed_mps: 0.5,
            plate_radius_m: crate::sim::plates::PLATE_REACH_M,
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
    /// had none in time (they show no openings).
    pub openings_from_scan: u64,
    pub junctions_without_scan: u64,
    /// Corridors followed by laser, and why each ended where it did.
    pub corridors_followed: u64,
    pub stops_wall_ahead: u64,
    pub stops_side_way: u64,
    pub stops_expected: u64,
    pub stops_max_length: u64,
    /// Corridors found closed (a wall across them well short of a junction): blocked.
    #[serde(default)]
    pub corridors_closed: u64,
    /// Corridors ended where the robot parked on the follower's last goal.
    #[serde(default)]
    pub stops_at_goal: u64,
    /// Motions stopped because the robot did not move while driven (answered `Aborted`).
    #[serde(default)]
    pub motions_stalled: u64,
    pub trigger_fired: u64,
    pub boards_detected: u64,
    pub plane_fits_failed: u64,
    /// Planes that came out as floor or ceiling, dropped.
    pub boards_not_upright: u64,
    pub boards_tracked: u64,
    /// Door plates seen (small one-line boards), and plate readings answered with a name.
    pub plates_seen: u64,
    pub plate_readings: u64,
    /// One-line boards taken for a plate already seen there (not tracked as boards).
    #[serde(default)]
    pub plates_seen_again: u64,
    /// Sightings and reads answered "unavailable" while the camera was silent.
    #[serde(default)]
    pub camera_silences: u64,
    /// Reads of a board the viewpoint did not show whole, made from the best whole view
    /// of it on the way there.
    #[serde(default)]
    pub reads_from_best_view: u64,
    /// Reads of a board from its viewpoint given its best whole view on the way there
    /// too, for a parser that fuses views (`offline` does).
    #[serde(default)]
    pub views_fused: u64,
    /// Reads whose viewpoint showed no whole view of the board within the wait.
    #[serde(default)]
    pub viewpoint_misses: u64,
    /// Odometry restarts (a driver restarted mid-mission), re-anchored.
    #[serde(default)]
    pub odometry_resets: u64,
    /// Level states heard from the robot, lift and stairs rides asked for, made, refused.
    #[serde(default)]
    pub level_states: u64,
    #[serde(default)]
    pub level_rides_asked: u64,
    #[serde(default)]
    pub level_rides_made: u64,
    #[serde(default)]
    pub level_rides_refused: u64,
    pub crops: u64,
    pub signs_published: u64,
    /// Targets published on the goal topic (corridor starts and ways back).
    pub goals_published: u64,
    pub twists_sent: u64,
    /// Distance driven by the odometry.
    pub odometer_m: f64,
    /// Wall time since the bridge connected (the mission's ticks can run behind it).
    #[serde(default)]
    pub wall_s: f64,
    pub trigger_ms_median: Option<f64>,
    /// Stamp to processing start, for frames the trigger ran on.
    pub frame_age_ms_median: Option<f64>,
    /// The node's CPU (all threads) a tick, median and 99th percentile, and over the
    /// whole mission (`ros::robot_world::tick_cpu`).
    #[serde(default)]
    pub cpu_ms_per_tick_median: Option<f64>,
    #[serde(default)]
    pub cpu_ms_per_tick_p99: Option<f64>,
    #[serde(default)]
    pub cpu_s: f64,
}

/// A camera that sent nothing for this long is silent (at 10 Hz, 20 frames missed).
const CAMERA_SILENT: Duration = Duration::from_secs(2);

pub struct RosWorld {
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
    level_state_in: Subscription<String>,
    level_request_out: Publisher<String>,
    /// The robot's newest level state (lifts and stairs where it stands), and when it
    /// came.
    level_state: Option<(crate::ros::levels::LevelState, Instant)>,
    /// Level changes made since the start (the odometry's `level`).
    levels_changed: i64,
    next_level_request: u64,
    trigger: SignTrigger,
    grouping: BoardGrouping,
    perception: Box<dyn PerceptionModel>,
    intrinsics: CameraIntrinsics,
    /// Whether `intrinsics` came from a `camera_info` (else the 640x480 default).
    intrinsics_from_info: bool,
    latest_image: Option<Image>,
    /// When the last camera frame came.
    last_frame_at: Option<Instant>,
    latest_scan: Option<LaserScan>,
    depth_frames: VecDeque<Image>,
    odometry_history: VecDeque<(f64, Pose2)>,
    odometry: Option<Pose2>,
    /// The last odometry message as sent, and when it came; the correction that
    /// re-anchors an odometry restarted at zero (identity until one is).
    last_odometry_raw: Option<([f64; 3], Instant)>,
    odometry_correction: Transform<Odom, DriverOdom>,
    /// Where the robot is as its own sensors tell it (never a floor-plan position).
    whereabouts: motion::Whereabouts,
    next_handle: u64,
    /// The board tracker and the door plates seen.
    watch: crate::perception::board_watch::BoardWatch,
    /// Per board, the best whole view of it seen so far (for a read when the viewpoint
    /// shows it no more); bounded by `best_views::MAX_BEST_VIEWS`.
    best_views: best_views::BestViews,
    processed: Option<boards::ProcessedFrame>,
    sightings: Vec<crate::world::SignSighting>,
    active: Option<motion::ActiveMotion>,
    last_tick: Option<Instant>,
    connected_at: Instant,
    dt_s: f64,
    stats: RosWorldStats,
    trigger_ms: Vec<f64>,
    frame_age_ms: Vec<f64>,
    tick_cpu: tick_cpu::TickCpu,
    /// Told every sensor message as it is taken in (`ros mission --mcap`).
    sensor_sink: Option<SensorSink>,
    /// Last: fields drop in order, and the readers and writers above must go before the
    /// node that owns their participant (RustDDS logs errors otherwise).
    node: Node,
    _context: ros2_client::Context,
}

/// A sensor message as the robot's drivers sent it (the odometry as the mission uses it:
/// re-anchored after a driver restart, in the odometry frame).
pub enum RobotSensor<'a> {
    Odometry(Pose2),
    Scan(&'a LaserScan),
    Image(&'a Image),
    Depth(&'a Image),
}

/// Receives every [`RobotSensor`] message as it is taken in.
pub type SensorSink = Box<dyn FnMut(RobotSensor<'_>) + Send>;

impl RosWorld {
    /// Joins the ROS graph, subscribes and advertises, and waits (bounded by
    /// `sensor_timeout`) for the first odometry message and camera frame.
    pub fn connect(
        options: &RosOptions,
        settings: RosWorldSettings,
        trigger: SignTrigger,
        perception: Box<dyn PerceptionModel>,
        dt_s: f64,
    ) -> Result<RosWorld, RosError> {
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
        let (level_state_topic, level_request_topic) = crate::ros::levels::level_topics(&node)?;
        let level_state_in = node
            .create_subscription::<String>(&level_state_topic, None)
            .map_err(dds)?;
        let level_request_out = node
            .create_publisher::<String>(&level_request_topic, None)
            .map_err(dds)?;
        super::spawn_spinner(&mut node)?;
        let mut world = RosWorld {
            level_state_in,
            level_request_out,
            level_state: None,
            levels_changed: 0,
            next_level_request: 1,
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
            trigger,
            grouping: BoardGrouping::default(),
            perception,
            intrinsics: CameraIntrinsics::default(),
            intrinsics_from_info: false,
            latest_image: None,
            last_frame_at: None,
            latest_scan: None,
            depth_frames: VecDeque::new(),
            odometry_history: VecDeque::new(),
            odometry: None,
            last_odometry_raw: None,
            odometry_correction: Transform::identity(),
            whereabouts: motion::Whereabouts::Junction {
                at_m: [0.0, 0.0],
                shown: None,
            },
            next_handle: 1,
            watch: Default::default(),
            best_views: best_views::BestViews::default(),
            processed: None,
            sightings: Vec::new(),
            active: None,
            last_tick: None,
            connected_at: Instant::now(),
            dt_s: dt_s.clamp(0.01, 1.0),
            stats: RosWorldStats::default(),
            trigger_ms: Vec::new(),
            frame_age_ms: Vec::new(),
            tick_cpu: tick_cpu::TickCpu::default(),
            sensor_sink: None,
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
        // The robot starts where it stands: a junction of its own map, whatever the
        // floor plan calls it.
        if let Some(p) = world.odometry {
            world.whereabouts = motion::Whereabouts::Junction {
                at_m: [p.x_m, p.y_m],
                shown: None,
            };
        }
        Ok(world)
    }

    pub fn stats(&self) -> RosWorldStats {
        let mut s = self.stats.clone();
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            crate::stats::percentile(&v, 0.5)
        };
        s.trigger_ms_median = median(&self.trigger_ms);
        s.frame_age_ms_median = median(&self.frame_age_ms);
        (s.cpu_ms_per_tick_median, s.cpu_ms_per_tick_p99, s.cpu_s) = self.tick_cpu.summary();
        s.boards_tracked = self.watch.tracker().len() as u64;
        let counts = self.watch.counts();
        (s.plates_seen, s.plates_seen_again) = (counts.plates_seen, counts.plates_seen_again);
        s.odometer_m = (s.odometer_m * 1000.0).round() / 1000.0;
        s.wall_s = (self.connected_at.elapsed().as_secs_f64() * 10.0).round() / 10.0;
        s
    }

    /// Sleeps until `dt_s` has passed since the last tick.
    /// How long the camera has been silent, when longer than [`CAMERA_SILENT`] (a driver
    /// down or restarting): the core then waits it out with a bounded back-off instead of
    /// taking the silence for a building without boards.
    fn camera_silent_s(&mut self) -> Option<f64> {
        self.drain_inputs();
        let silent = self.last_frame_at?.elapsed();
        (silent >= CAMERA_SILENT).then_some(silent.as_secs_f64())
    }

    /// The camera's intrinsics from its `camera_info`, waiting up to `wait` for the first
    /// one; `None` when none came.
    pub fn camera_intrinsics_within(&mut self, wait: Duration) -> Option<CameraIntrinsics> {
        let started = Instant::now();
        loop {
            self.drain_inputs();
            if self.intrinsics_from_info {
                return Some(self.intrinsics);
            }
            if started.elapsed() >= wait {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn info_topic(&self) -> &str {
        &self.settings.info_topic
    }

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
                    // The level counts the rides the robot made (`ros::levels`).
                    Some(odometry) => WorldResponse::Localized {
                        odometry: Pose2 {
                            level: self.levels_changed,
                            ..odometry
                        },
                        location: self.location(),
                        openings: self.openings(),
                    },
                    None => WorldResponse::Unavailable {
                        reason: "no odometry".into(),
                    },
                }
            }
            WorldRequest::Sightings | WorldRequest::ReadSign { .. }
                if self.camera_silent_s().is_some() =>
            {
                let silent_s = self.camera_silent_s().unwrap_or_default();
                self.stats.camera_silences += 1;
                WorldResponse::Unavailable {
                    reason: format!(
                        "no camera frame on {} for {silent_s:.0} s",
                        self.settings.image_topic
                    ),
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
            // An endpoint that does not answer is an outage the core waits out.
            WorldRequest::ReadSign { track_id } => {
                crate::sim::perception::reading_response(self.read_sign(*track_id))
            }
            // A robot does not know where it is on the floor plan: no pose, only the
            // distance its odometry drove.
            WorldRequest::GroundTruth => {
                self.drain_inputs();
                WorldResponse::GroundTruth {
                    pose: None,
                    travelled_m: Some(self.stats.odometer_m),
                }
            }
        }
    }

    fn end_tick(&mut self, _dt_s: f64) {
        self.tick_cpu.end_tick();
        self.pace();
    }
}

impl RosWorld {
    /// Called with every camera frame, scan and odometry message as it is taken in (for a
    /// run's MCAP: the robot's own streams, as a bag of it would hold them).
    pub fn on_sensors(&mut self, f: impl FnMut(RobotSensor<'_>) + Send + 'static) {
        self.sensor_sink = Some(Box::new(f));
    }
}
