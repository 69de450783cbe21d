//! Argument groups several subcommands share (`#[command(flatten)]`), so a flag is spelled,
//! defaulted and documented once: `mission` and `ros mission` take the same map, goal and
//! way-finding flags, and those two and `replay` write the same report and pictures;
//! `ros mission` and `sim-robot` name the robot's topics alike.

use clap::Args;
use signnav::mission::Strategy;
use std::path::PathBuf;

/// The floor plan and the goal on it.
#[derive(Args, Debug)]
pub struct MapGoalArgs {
    /// Floor plan (GeoJSON); default: the embedded hospital.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// The place to go to, as a sign would name it (`signnav map places FILE` lists them);
    /// needed with `--map` (the embedded hospital's default is "Tower B").
    #[arg(long)]
    pub goal: Option<String>,
}

impl MapGoalArgs {
    /// The goal: `--goal`, or "Tower B" on the embedded hospital; refused without one on
    /// a map of the user's (a goal silently taken from the demo would name nothing there).
    pub fn goal(&self) -> Result<String, super::BadInput> {
        match (&self.goal, &self.map) {
            (Some(goal), _) => Ok(goal.clone()),
            (None, None) => Ok("Tower B".to_string()),
            (None, Some(map)) => Err(super::BadInput(format!(
                "--goal is needed with --map {}: `signnav map places {}` lists its places",
                map.display(),
                map.display()
            ))),
        }
    }
}

/// How the robot finds its way.
#[derive(Args, Debug)]
pub struct WayFindingArgs {
    /// signs (localize on the floor plan from what it senses), mapless (follow cues, no
    /// plan), explore (read no signs) or oracle (told its start: the simulator only).
    #[arg(long, value_enum, default_value_t = Strategy::Signs)]
    pub strategy: Strategy,
    /// `signs` reads every board it meets, also once it is sure where it is (by default
    /// it passes boards by when its belief holds one pose with probability >= 0.8).
    #[arg(long)]
    pub read_every_board: bool,
}

/// The report and the pictures a mission (run, replayed or on a robot) writes at its end.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Write the report (JSON) to FILE, or `-` for stdout.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Draw the floor plan, signs, trajectory and readings (.svg or .png).
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Draw how the belief narrowed, one panel per update, and the robot's own map
    /// (.svg or .png).
    #[arg(long)]
    pub render_belief: Option<PathBuf>,
    /// Write the run as MCAP (ROS 2 messages, CDR with their schemas) for Foxglove and
    /// `ros2 bag`: tf, odometry, scans, the floor plan, the boards read and the robot's
    /// own map as markers, goals, events and tree ticks (docs/FORMATS.md section 9).
    /// Streamed: a killed run leaves the file readable up to its last 10 s.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// With --mcap: a laser scan every N ticks (1: each tick, 10 Hz; 0: none), to bound
    /// the file's size.
    #[arg(long, default_value_t = 1, requires = "mcap",
          value_parser = clap::value_parser!(u64).range(0..=10_000))]
    pub mcap_scan_every: u64,
    /// With --mcap: every Nth camera frame (0: none), of a robot's camera on `ros
    /// mission` or the rendered camera (`--perception rendered`); a 640x480 frame is 0.9 MB
    /// before compression.
    #[arg(long, default_value_t = 10, requires = "mcap",
          value_parser = clap::value_parser!(u64).range(0..=100_000))]
    pub mcap_images_every: u64,
}

/// A number from the command line within `[min, max]` (finite), for clap's `value_parser`.
fn number_in(text: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = text.parse().map_err(|e| format!("{text:?}: {e}"))?;
    if v.is_finite() && (min..=max).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{text:?} is not between {min} and {max}{unit}"))
    }
}

/// A share or chance: a number from 0 to 1.
pub fn share(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 1.0, "")
}

/// Seconds, from 0 to a day.
#[cfg_attr(not(all(feature = "vlm", feature = "onnx")), allow(dead_code))] // vlm-replay's
pub fn seconds_up_to_a_day(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 86_400.0, " seconds")
}

/// A number from the command line in `(0, max]`.
fn positive_up_to(text: &str, max: f64, unit: &str) -> Result<f64, String> {
    let v = number_in(text, 0.0, max, unit)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{text:?} is not more than 0{unit}"))
    }
}

/// A time limit or a wait: more than 0 seconds, at most a year.
#[allow(dead_code)] // some flags come with features
pub fn positive_seconds(text: &str) -> Result<f64, String> {
    positive_up_to(text, 3.2e7, " seconds")
}

/// A moment or a wait that may be 0: 0 seconds to a year.
#[allow(dead_code)] // some flags come with features
pub fn seconds(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 3.2e7, " seconds")
}

/// A distance or a height: more than 0 metres, at most 1,000 km.
#[allow(dead_code)] // some flags come with features
pub fn positive_metres(text: &str) -> Result<f64, String> {
    positive_up_to(text, 1e6, " m")
}

/// A coordinate in a map frame: metres within 10,000 km of its origin.
#[allow(dead_code)] // some flags come with features
pub fn coordinate_m(text: &str) -> Result<f64, String> {
    number_in(text, -1e7, 1e7, " m")
}

/// A heading or a yaw, degrees from -360 to 360.
#[allow(dead_code)] // some flags come with features
pub fn degrees(text: &str) -> Result<f64, String> {
    number_in(text, -360.0, 360.0, " degrees")
}

/// A robot's speed: more than 0, at most 10 m/s.
#[allow(dead_code)] // some flags come with features
pub fn speed_mps(text: &str) -> Result<f64, String> {
    positive_up_to(text, 10.0, " m/s")
}

/// A sensor rate: more than 0, at most 1 kHz.
#[allow(dead_code)] // some flags come with features
pub fn rate_hz(text: &str) -> Result<f64, String> {
    positive_up_to(text, 1000.0, " Hz")
}

/// A camera's horizontal field of view: 1 to 179 degrees.
#[allow(dead_code)] // some flags come with features
pub fn field_of_view_deg(text: &str) -> Result<f64, String> {
    number_in(text, 1.0, 179.0, " degrees")
}

/// A sampling temperature: 0 to 2.
pub fn temperature(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 2.0, "")
}

/// How many per unit on average (places per junction): 0 to 100.
pub fn per_unit(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 100.0, "")
}

/// The robot's topics, as a driver stack names them by default.
#[derive(Args, Debug)]
pub struct RobotTopics {
    /// Colour camera frames (`sensor_msgs/Image`, rgb8 or bgr8).
    #[arg(long, default_value = "/camera/image_raw")]
    pub image_topic: String,
    /// Depth frames aligned with the camera (`sensor_msgs/Image`, 16UC1 mm or 32FC1 m).
    #[arg(long, default_value = "/camera/depth/image_raw")]
    pub depth_topic: String,
    /// The camera's intrinsics (`sensor_msgs/CameraInfo`).
    #[arg(long, default_value = "/camera/camera_info")]
    pub info_topic: String,
    /// Wheel or visual odometry (`nav_msgs/Odometry`), the robot's own frame.
    #[arg(long, default_value = "/odom")]
    pub odom_topic: String,
    /// The 2D laser scan (`sensor_msgs/LaserScan`) the corridors are read from.
    #[arg(long, default_value = "/scan")]
    pub scan_topic: String,
    /// Velocity commands out (`geometry_msgs/Twist`).
    #[arg(long, default_value = "/cmd_vel")]
    pub cmd_vel_topic: String,
}
