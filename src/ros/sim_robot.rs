//! `signnav sim-robot`: the simulator as a ROS 2 robot in its own process. It publishes
//! rendered camera frames (`sensor_msgs/Image` rgb8), camera info, depth (32FC1, metres)
//! odometry and a 2D laser scan (ray-cast in the floor plan's corridors, with range noise
//! and dropouts; see `sim::corridors`), and drives by `geometry_msgs/Twist` on `cmd_vel`.
//! Stamps are wall-clock time (as a robot's drivers stamp them), so a subscriber can
//! measure latency.

use super::msgs::*;
use super::{node, topic, RosError, RosOptions};
use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::sim::camera_render::{CameraPose, SceneRenderer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

#[derive(Clone, Debug)]
pub struct SimRobotSettings {
    pub rate_hz: f64,
    /// Stop after this many frames (None: run until `duration`).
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
    /// Draw door plates (see `sim::board::door_plates`) in the camera frames.
    pub door_plates: bool,
    /// Set (by a signal handler) to stop the robot and return the summary.
    pub stop: Arc<AtomicBool>,
}

/// What the robot did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SimRobotSummary {
    pub frames_published: u64,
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
    /// The true distance driven (map frame), metres.
    pub driven_m: f64,
    pub wall_s: f64,
}

pub fn wall_stamp() -> Time {
    let t = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: t.as_secs() as i32,
        nanosec: t.subsec_nanos(),
    }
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
    let nav = std::sync::Arc::new(std::sync::Mutex::new(super::navigate::NavState {
        map_from_odom: Some([
            settings.start.x_m,
            settings.start.y_m,
            settings.start.heading_rad,
        ]),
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
    let k = CameraIntrinsics::default();
    let mut renderer = SceneRenderer::new();
    // The plates beside the places' doors, which the mission reads to know it arrived.
    let plates = if settings.door_plates {
        crate::sim::board::door_plates(plan)
    } else {
        Vec::new()
    };
    let corridors = crate::sim::corridors::CorridorSpace::from_plan(
        plan,
        crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M,
    );
    // Scan noise is seeded: the same run publishes the same scans.
    let mut scan_rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    let mut pose = settings.start;
    let mut twist = Twist::default();
    let period = Duration::from_secs_f64(1.0 / settings.rate_hz.clamp(0.1, 100.0));
    let started = Instant::now();
    let mut summary = SimRobotSummary::default();
    // The odom frame: origin and heading zero at the start (REP 105).
    let map_from_odom = [pose.x_m, pose.y_m, pose.heading_rad];
    let mut next = Instant::now();
    while started.elapsed() < settings.duration
        && settings.frames.is_none_or(|n| summary.frames_published < n)
        && !settings.stop.load(Ordering::Relaxed)
    {
        while let Ok(Some((t, _))) = cmd_vel.take() {
            twist = t;
            summary.twists_received += 1;
        }
        let dt = period.as_secs_f64();
        let to_odom =
            |x: f64, y: f64, yaw: f64| crate::geometry::to_child_frame(&map_from_odom, [x, y, yaw]);
        let target = {
            let s = super::navigate::lock(&nav);
            s.target
        };
        let mut command = twist;
        if let Some([tx, ty, _]) = target {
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
        pose.heading_rad += command.angular.z * dt;
        pose.x_m += command.linear.x * dt * pose.heading_rad.cos();
        pose.y_m += command.linear.x * dt * pose.heading_rad.sin();
        summary.driven_m += (command.linear.x * dt).abs();
        {
            let mut s = super::navigate::lock(&nav);
            s.odom_pose = to_odom(pose.x_m, pose.y_m, pose.heading_rad);
            if let Some([tx, ty, _]) = s.target {
                if (tx - s.odom_pose[0]).hypot(ty - s.odom_pose[1]) <= 0.1 {
                    s.reached = true;
                }
            }
        }
        let frame = renderer.render(plan, &k, &pose, &plates);
        let stamp = wall_stamp();
        let camera_header = Header {
            stamp,
            frame_id: "camera_optical".into(),
        };
        let (w, h) = frame.rgb.dimensions();
        let image = Image {
            header: camera_header.clone(),
            height: h,
            width: w,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: w * 3,
            data: frame.rgb.into_raw(),
        };
        let depth_bytes: Vec<u8> = frame
            .depth_m
            .iter()
            .flat_map(|d| if d.is_finite() { *d } else { 0.0 }.to_le_bytes())
            .collect();
        let depth = Image {
            header: camera_header.clone(),
            height: h,
            width: w,
            encoding: "32FC1".into(),
            is_bigendian: 0,
            step: w * 4,
            data: depth_bytes,
        };
        let info = CameraInfo {
            header: camera_header,
            height: h,
            width: w,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                k.fx_px, 0.0, k.cx_px, 0.0, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
            ..CameraInfo::default()
        };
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
        image_pub
            .publish(image)
            .map_err(|e| write(format!("{e:?}")))?;
        depth_pub
            .publish(depth)
            .map_err(|e| write(format!("{e:?}")))?;
        info_pub
            .publish(info)
            .map_err(|e| write(format!("{e:?}")))?;
        odom_pub
            .publish(odom)
            .map_err(|e| write(format!("{e:?}")))?;
        scan_pub
            .publish(scan)
            .map_err(|e| write(format!("{e:?}")))?;
        summary.scans_published += 1;
        summary.frames_published += 1;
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
