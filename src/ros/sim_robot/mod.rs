//! `signnav sim-robot`: the simulator as a ROS 2 robot in its own process. It publishes
//! rendered camera frames (`sensor_msgs/Image` rgb8), camera info, depth (32FC1, metres)
//! odometry and a 2D laser scan (ray-cast in the floor plan's corridors, with range noise
//! and dropouts; see `sim::corridors`), and drives by `geometry_msgs/Twist` on `cmd_vel`.
//! Stamps are wall-clock time (as a robot's drivers stamp them), so a subscriber can
//! measure latency.
//!
//! The robot's one real-time loop (drive, faults, sensors, level rides, state file) reads
//! best unbroken here; its side of the level interface is `sim_robot::level_rides`, its
//! camera messages `sim_robot::camera`, the interface and the navigation server
//! `ros::levels` and `ros::navigate`.

mod camera;
mod level_rides;

use camera::camera_messages;
use level_rides::LevelRides;

use super::msgs::*;
use super::{node, topic, RosError, RosOptions};
use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::geometry::{self, Map, Odom, Robot, Transform};
use crate::sim::camera_render::{CameraPose, SceneRenderer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct SimRobotSettings {
    /// The camera: image size and field of view (camera_info says so too).
    pub camera: CameraIntrinsics,
    pub rate_hz: f64,
    /// Camera frames on every Nth tick only (1: every tick).
    pub camera_every: u64,
    /// Stop after this many ticks (None: run until `duration`).
    pub frames: Option<u64>,
    pub duration: Duration,
    pub start: CameraPose,
    pub image_topic: String,
    pub depth_topic: String,
    pub info_topic: String,
    pub odom_topic: String,
    pub scan_topic: String,
    pub cmd_vel_topic: String,
    /// Before the first frame, wait up to this long for a camera subscriber (frames sent
    /// before one matches are lost to it).
    pub wait_for_subscriber: Duration,
    /// Which doors carry plates in the camera frames: the plates of `sim::plates`, the
    /// same ones in the same places as the simulator's.
    pub plates: crate::sim::plates::PlateModel,
    /// Set (by a signal handler) to stop the robot and return the summary.
    pub stop: Arc<AtomicBool>,
    /// Robot faults, each `at_s` seconds after the first `/cmd_vel` message (the mission's
    /// start): `stall`, `camera-outage` or `odometry-slip` (see `sim::faults`).
    pub faults: Vec<crate::sim::faults::RobotFault>,
    /// The route node id the robot first started at (kept in the state file).
    pub start_node_id: i64,
    /// Written about once a second (whole, by rename): where the robot truly is, so a
    /// restarted `sim-robot --resume FILE` carries on from there.
    pub state_file: Option<std::path::PathBuf>,
    /// Carried over from the state of a run that was stopped (`--resume`).
    pub resumed: Option<SimRobotState>,
    /// The goal's nodes, when there is a goal: a fire door is only shut where there is a
    /// way around it to them.
    pub goal_nodes: Vec<usize>,
}

/// The kinds of fault `sim-robot` plays; the others are the simulator's (`mission
/// --fault`): a closed corridor needs the plan's edges, a reader outage the reader.
pub const SIM_ROBOT_FAULTS: [crate::sim::faults::RobotFaultKind; 4] = [
    crate::sim::faults::RobotFaultKind::BlockedCorridor,
    crate::sim::faults::RobotFaultKind::Stall,
    crate::sim::faults::RobotFaultKind::CameraOutage,
    crate::sim::faults::RobotFaultKind::OdometrySlip,
];

/// What a restarted robot needs of the run before it: where it truly is (map frame) and
/// how far it had driven (the judge's SPL covers the whole mission).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimRobotState {
    pub pose_map: [f64; 3],
    pub level: i64,
    pub driven_m: f64,
    /// The first start's route node id (the judge's shortest path starts there).
    pub start_node_id: i64,
}

/// Writes `state` to `path` whole (a temporary file renamed over it), so a reader never
/// sees half of one.
fn write_state(path: &std::path::Path, state: &SimRobotState) -> std::io::Result<()> {
    let text = serde_json::to_string(state).map_err(std::io::Error::other)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// What the robot did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SimRobotSummary {
    /// Ticks run: odometry and a scan on each (the camera on every `camera_every`th).
    pub frames_published: u64,
    /// Camera frames (image, depth, camera_info) published: every `camera_every`th tick
    /// while the camera is not withheld.
    pub camera_frames_published: u64,
    pub scans_published: u64,
    pub twists_received: u64,
    pub goals_received: u64,
    pub goals_succeeded: u64,
    pub goals_canceled: u64,
    pub goals_rejected: u64,
    /// Where the robot ended, `[x, y, heading]` in the floor plan's frame, and on which
    /// level.
    pub final_pose_map: [f64; 3],
    pub final_level: i64,
    /// The true distance driven (map frame), metres; a lift or stairs ride counts its
    /// travel cost, as the simulator and `shortest_path_m` do.
    pub driven_m: f64,
    /// Lift and stairs rides made on request.
    pub level_rides: u64,
    /// What the fault did: twist messages ignored by a stall, frames not sent during a
    /// camera outage, whether the odometry slipped.
    pub stalled_twists: u64,
    pub frames_withheld: u64,
    pub odometry_slipped: bool,
    /// The plan's edge a `blocked-corridor` fault shut a fire door across (its id), and
    /// the motion steps the door stopped.
    pub closed_edge_id: Option<i64>,
    pub door_stopped_steps: u64,
    pub wall_s: f64,
}

pub fn run(
    plan: &FloorPlan,
    options: &RosOptions,
    settings: &SimRobotSettings,
) -> Result<SimRobotSummary, RosError> {
    let context = options.context()?;
    let mut node = node(&context, "sim_robot")?;
    let qos = options.sensor_qos();
    let reliable = ros2_client::QosProfile::publisher_default();
    let dds = |e: ros2_client::CreateError| RosError::Dds(e.to_string());
    let image_pub = node
        .create_publisher::<Image>(
            &topic(&node, &settings.image_topic, "sensor_msgs", "Image", &qos)?,
            None,
        )
        .map_err(dds)?;
    let depth_pub = node
        .create_publisher::<Image>(
            &topic(&node, &settings.depth_topic, "sensor_msgs", "Image", &qos)?,
            None,
        )
        .map_err(dds)?;
    let info_pub = node
        .create_publisher::<CameraInfo>(
            &topic(
                &node,
                &settings.info_topic,
                "sensor_msgs",
                "CameraInfo",
                &qos,
            )?,
            None,
        )
        .map_err(dds)?;
    let odom_pub = node
        .create_publisher::<Odometry>(
            &topic(
                &node,
                &settings.odom_topic,
                "nav_msgs",
                "Odometry",
                &reliable,
            )?,
            None,
        )
        .map_err(dds)?;
    let scan_pub = node
        .create_publisher::<LaserScan>(
            &topic(
                &node,
                &settings.scan_topic,
                "sensor_msgs",
                "LaserScan",
                &qos,
            )?,
            None,
        )
        .map_err(dds)?;
    let cmd_vel = node
        .create_subscription::<Twist>(
            &topic(
                &node,
                &settings.cmd_vel_topic,
                "geometry_msgs",
                "Twist",
                &reliable,
            )?,
            None,
        )
        .map_err(dds)?;
    let (level_state_topic, level_request_topic) = super::levels::level_topics(&node)?;
    let level_state_pub = node
        .create_publisher::<String>(&level_state_topic, None)
        .map_err(dds)?;
    let level_requests = node
        .create_subscription::<String>(&level_request_topic, None)
        .map_err(dds)?;
    let nav = std::sync::Arc::new(std::sync::Mutex::new(super::navigate::NavState {
        map_from_odom: Some(
            geometry::Pose::<Map>::new(
                settings.start.x_m,
                settings.start.y_m,
                settings.start.heading_rad,
            )
            .as_origin_of(),
        ),
        ..super::navigate::NavState::default()
    }));
    super::navigate::spawn_server(&mut node, "/navigate_to_pose", std::sync::Arc::clone(&nav))?;
    super::spawn_spinner(&mut node)?;
    let waiting = Instant::now();
    // Time first: asking for the count before the spinner has registered the publisher
    // logs an error, so do not ask when there is no wait.
    while waiting.elapsed() < settings.wait_for_subscriber
        && image_pub.get_subscription_count(&node) == 0
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    // Matching is two-sided: give the subscriber's side a moment to finish too.
    if waiting.elapsed() < settings.wait_for_subscriber {
        std::thread::sleep(Duration::from_millis(200));
    }
    let k = settings.camera;
    let mut renderer = SceneRenderer::new();
    // The plates beside the places' doors, which the mission reads to know it arrived.
    let plates = crate::sim::plates::door_plates(plan, settings.plates);
    let mut corridors = crate::sim::corridors::CorridorSpace::from_plan(
        plan,
        crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M,
    );
    // Scan noise is seeded: the same run publishes the same scans.
    let mut scan_rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    let mut pose = settings.start;
    if let Some(resumed) = &settings.resumed {
        [pose.x_m, pose.y_m, pose.heading_rad] = resumed.pose_map;
        pose.level = resumed.level;
    }
    let mut twist = Twist::default();
    let period = Duration::from_secs_f64(1.0 / settings.rate_hz.clamp(0.1, 100.0));
    let started = Instant::now();
    let mut summary = SimRobotSummary {
        driven_m: settings.resumed.as_ref().map_or(0.0, |r| r.driven_m),
        ..SimRobotSummary::default()
    };
    // The odom frame: origin and heading zero at the start (REP 105); a restarted
    // driver starts it afresh where the robot stands.
    let mut map_from_odom: Transform<Map, Odom> =
        geometry::Pose::<Map>::new(pose.x_m, pose.y_m, pose.heading_rad).as_origin_of();
    super::navigate::lock(&nav).map_from_odom = Some(map_from_odom);
    let faults = settings.faults.clone();
    // The fault's clock starts with the mission's first command.
    let mut mission_started: Option<Instant> = None;
    let mut last_state_write = Instant::now();
    let mut next = Instant::now();
    let mut levels = LevelRides::default();
    let mut door: Option<super::fire_door::FireDoor> = None;
    let mut tick: u64 = 0;
    while started.elapsed() < settings.duration
        && settings.frames.is_none_or(|n| summary.frames_published < n)
        && !settings.stop.load(Ordering::Relaxed)
    {
        let fault_t_s = mission_started.map(|t| t.elapsed().as_secs_f64());
        let fault_on = |kind| fault_t_s.is_some_and(|t| faults.iter().any(|f| f.active(kind, t)));
        let stalled = fault_on(crate::sim::faults::RobotFaultKind::Stall);
        while let Ok(Some((t, _))) = cmd_vel.take() {
            mission_started.get_or_insert_with(Instant::now);
            summary.twists_received += 1;
            if stalled {
                summary.stalled_twists += 1;
                twist = Twist::default();
            } else {
                twist = t;
            }
        }
        if stalled {
            twist = Twist::default();
        }
        let slip_due = fault_t_s.is_some_and(|t| {
            faults
                .iter()
                .any(|f| f.kind == crate::sim::faults::RobotFaultKind::OdometrySlip && t >= f.at_s)
        });
        {
            if slip_due && !summary.odometry_slipped {
                // The wheels slipped: the odometry jumps 1 m to the left and 20 degrees
                // while the robot stays where it is.
                let odom_from_robot: Transform<Odom, Robot> = (map_from_odom.inverse()
                    * geometry::Pose::new(pose.x_m, pose.y_m, pose.heading_rad))
                .as_origin_of();
                let slipped =
                    odom_from_robot * geometry::Pose::<Robot>::new(0.0, 1.0, 20f64.to_radians());
                // The odom frame moves so that the true pose reads as `slipped`.
                map_from_odom = Transform::placing(
                    geometry::Pose::new(pose.x_m, pose.y_m, pose.heading_rad),
                    slipped,
                );
                summary.odometry_slipped = true;
                let mut s = super::navigate::lock(&nav);
                s.map_from_odom = Some(map_from_odom);
            }
        }
        let dt = period.as_secs_f64();
        let odom_from_map = map_from_odom.inverse();
        let to_odom = |x: f64, y: f64, yaw: f64| {
            let p = odom_from_map * geometry::Pose::<Map>::new(x, y, yaw);
            [p.x_m(), p.y_m(), p.heading_rad()]
        };
        let target = {
            let s = super::navigate::lock(&nav);
            s.target
        };
        let mut command = twist;
        let mut level_changed = false;
        while let Ok(Some((text, _))) = level_requests.take() {
            levels.hear(plan, &pose, &text);
            level_changed = true;
        }
        if let Some(arrived) = levels.ride_over(plan) {
            pose.x_m = arrived.x_m;
            pose.y_m = arrived.y_m;
            pose.level = arrived.level;
            summary.driven_m += arrived.travel_m;
            summary.level_rides += 1;
            level_changed = true;
        }
        if levels.riding() {
            // In the lift (or on the stairs): the drive does not move the robot.
            twist = Twist::default();
            command = Twist::default();
        } else if let Some([tx, ty, _]) = target {
            // Drive a NavigateToPose goal: turn towards it, then go at up to 1 m/s.
            let here = to_odom(pose.x_m, pose.y_m, pose.heading_rad);
            let (ex, ey) = (tx - here[0], ty - here[1]);
            let distance = ex.hypot(ey);
            let turn = crate::geometry::wrap_rad(ey.atan2(ex) - here[2]);
            command = Twist::default();
            if distance > 0.1 {
                command.angular.z = (turn / dt).clamp(-1.5, 1.5);
                command.linear.x = if turn.abs() < 0.3 {
                    distance.min(1.0)
                } else {
                    0.0
                };
            }
        }
        let door_due = fault_t_s.is_some_and(|t| {
            faults.iter().any(|f| {
                f.kind == crate::sim::faults::RobotFaultKind::BlockedCorridor && t >= f.at_s
            })
        });
        // Shut in front of the robot as it drives off along a corridor, not before.
        if door_due && door.is_none() && command.linear.x > 0.1 {
            let here = crate::geometry::Pose2 {
                x_m: pose.x_m,
                y_m: pose.y_m,
                heading_rad: pose.heading_rad,
                level: pose.level,
            };
            door = super::fire_door::FireDoor::ahead_of(
                plan,
                &here,
                &settings.goal_nodes,
                crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M,
            );
            if let Some(d) = &door {
                corridors.add_wall(d.level, d.ends_m);
                summary.closed_edge_id = Some(plan.edges[d.edge].id);
                tracing::info!(
                    "fault: a fire door shut across edge {} ({:.1}, {:.1})-({:.1}, {:.1})",
                    plan.edges[d.edge].id,
                    d.ends_m[0][0],
                    d.ends_m[0][1],
                    d.ends_m[1][0],
                    d.ends_m[1][1]
                );
            }
        }
        pose.heading_rad += command.angular.z * dt;
        let step = [
            pose.x_m + command.linear.x * dt * pose.heading_rad.cos(),
            pose.y_m + command.linear.x * dt * pose.heading_rad.sin(),
        ];
        if door
            .as_ref()
            .is_some_and(|d| d.blocks(pose.level, [pose.x_m, pose.y_m], step))
        {
            // The door stops the robot where it stands (it may still turn).
            summary.door_stopped_steps += 1;
        } else {
            [pose.x_m, pose.y_m] = step;
            summary.driven_m += (command.linear.x * dt).abs();
        }
        {
            let mut s = super::navigate::lock(&nav);
            s.odom_pose = to_odom(pose.x_m, pose.y_m, pose.heading_rad);
            if let Some([tx, ty, _]) = s.target {
                if (tx - s.odom_pose[0]).hypot(ty - s.odom_pose[1]) <= 0.1 {
                    s.reached = true;
                }
            }
        }
        let stamp = wall_stamp();
        let camera_due = tick % settings.camera_every.max(1) == 0;
        let camera_withheld = fault_on(crate::sim::faults::RobotFaultKind::CameraOutage);
        // Rendered only when published: at 1280x960 a frame is most of a tick's work.
        let camera = (camera_due && !camera_withheld).then(|| {
            let frame = renderer.render(plan, &k, &pose, &plates);
            camera_messages(frame, &k, stamp)
        });
        let ranges = crate::sim::sensors::laser_scan(
            &corridors,
            &crate::geometry::Pose2 {
                x_m: pose.x_m,
                y_m: pose.y_m,
                heading_rad: pose.heading_rad,
                level: pose.level,
            },
            &mut scan_rng,
        );
        let increment = std::f64::consts::TAU / ranges.len() as f64;
        let scan = LaserScan {
            header: Header {
                stamp,
                frame_id: "base_scan".into(),
            },
            angle_min: -std::f32::consts::PI,
            angle_max: (std::f64::consts::PI - increment) as f32,
            angle_increment: increment as f32,
            time_increment: 0.0,
            scan_time: period.as_secs_f32(),
            range_min: 0.05,
            range_max: crate::sim::sensors::LASER_RANGE_M as f32,
            ranges,
            intensities: Vec::new(),
        };
        let [odom_x, odom_y, odom_yaw] = to_odom(pose.x_m, pose.y_m, pose.heading_rad);
        let odom = Odometry {
            header: Header {
                stamp,
                frame_id: "odom".into(),
            },
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Vector3 {
                        x: odom_x,
                        y: odom_y,
                        z: 0.0,
                    },
                    orientation: Quaternion::from_yaw(odom_yaw),
                },
                covariance: [0.0; 36],
            },
            twist: TwistWithCovariance {
                twist: command,
                covariance: [0.0; 36],
            },
        };
        let write = |e: String| RosError::Dds(e);
        if camera_due && camera_withheld {
            summary.frames_withheld += 1;
        }
        if let Some((image, depth, info)) = camera {
            summary.camera_frames_published += 1;
            image_pub
                .publish(image)
                .map_err(|e| write(format!("{e:?}")))?;
            depth_pub
                .publish(depth)
                .map_err(|e| write(format!("{e:?}")))?;
            info_pub
                .publish(info)
                .map_err(|e| write(format!("{e:?}")))?;
        }
        odom_pub
            .publish(odom)
            .map_err(|e| write(format!("{e:?}")))?;
        scan_pub
            .publish(scan)
            .map_err(|e| write(format!("{e:?}")))?;
        summary.scans_published += 1;
        summary.frames_published += 1;
        // The level state at 2 Hz, and at once when a ride starts or ends.
        if level_changed || tick % 5 == 0 {
            let state = levels.state(plan, &pose, map_from_odom.yaw_rad());
            if let Ok(text) = serde_json::to_string(&state) {
                level_state_pub
                    .publish(text)
                    .map_err(|e| write(format!("{e:?}")))?;
            }
        }
        tick += 1;
        if let Some(path) = &settings.state_file {
            if last_state_write.elapsed() >= Duration::from_secs(1) {
                last_state_write = Instant::now();
                let state = SimRobotState {
                    pose_map: [pose.x_m, pose.y_m, pose.heading_rad],
                    level: pose.level,
                    driven_m: summary.driven_m,
                    start_node_id: settings.start_node_id,
                };
                if let Err(e) = write_state(path, &state) {
                    tracing::warn!("cannot write the robot's state to {}: {e}", path.display());
                }
            }
        }
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
    summary.wall_s = started.elapsed().as_secs_f64();
    summary.final_pose_map = [pose.x_m, pose.y_m, pose.heading_rad];
    summary.final_level = pose.level;
    {
        let s = super::navigate::lock(&nav);
        summary.goals_received = s.goals_received;
        summary.goals_succeeded = s.goals_succeeded;
        summary.goals_canceled = s.goals_canceled;
        summary.goals_rejected = s.goals_rejected;
    }
    Ok(summary)
}
