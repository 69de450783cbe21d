//! `signnav ros ...`: the ROS 2 side of the bridge.

use crate::cli::stdout::outln;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::{Args, Subcommand};
use signnav::ros::watch::{run as run_watch, WatchSettings};
use signnav::ros::RosOptions;
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum RosCommand {
    /// Subscribe to a camera stream: count frames, measure latency, optionally run the
    /// sign trigger on each frame and publish its decisions.
    Watch(WatchArgs),
    /// Send a Nav2 NavigateToPose goal (odom or map frame) and wait for its result; with
    /// --cancel-after-s, cancel it first, as a halted tree action does.
    Goto(GotoArgs),
    /// Run a mission on a robot over ROS 2: camera, depth and odometry in; NavigateToPose
    /// goals and Twist out; each parsed sign, the goal, the belief and events published.
    Mission(Box<super::ros_mission::RosMissionArgs>),
}

#[derive(Args, Debug)]
pub struct GotoArgs {
    /// Goal x in the goal frame, metres.
    #[arg(long, allow_hyphen_values = true, value_parser = super::shared_args::coordinate_m)]
    pub x: f64,
    /// Goal y in the goal frame, metres.
    #[arg(long, allow_hyphen_values = true, value_parser = super::shared_args::coordinate_m)]
    pub y: f64,
    /// Goal heading, degrees counter-clockwise from the frame's x axis.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = super::shared_args::degrees)]
    pub yaw_deg: f64,
    /// Frame of the goal pose: odom, or map (for a robot localized in the map).
    #[arg(long, default_value = "odom")]
    pub frame: String,
    /// The NavigateToPose action's name.
    #[arg(long, default_value = "/navigate_to_pose")]
    pub action: String,
    /// Cancel the goal after this many seconds (to try cancellation).
    #[arg(long, value_parser = super::shared_args::seconds)]
    pub cancel_after_s: Option<f64>,
    /// Give up waiting for the result after this many seconds.
    #[arg(long, default_value_t = 60.0, value_parser = super::shared_args::positive_seconds)]
    pub timeout_s: f64,
    /// Only 127.0.0.1: nothing leaves the machine.
    #[arg(long)]
    pub localhost_only: bool,
}

#[derive(Args, Debug)]
pub struct WatchArgs {
    /// Camera frames to watch.
    #[arg(long, default_value = "/camera/image_raw")]
    pub image_topic: String,
    /// Where each trigger decision is published (with --trigger).
    #[arg(long, default_value = "/signnav/trigger")]
    pub decision_topic: String,
    /// Stop after N frames.
    #[arg(long, default_value_t = 100)]
    pub frames: u64,
    /// Give up after this many seconds in all.
    #[arg(long, default_value_t = 60.0, value_parser = super::shared_args::positive_seconds)]
    pub timeout_s: f64,
    /// Stop when no frame came for this long (after the first).
    #[arg(long, default_value_t = 3.0, value_parser = super::shared_args::positive_seconds)]
    pub idle_timeout_s: f64,
    /// Run the sign trigger on every frame (needs the OCR models).
    #[arg(long)]
    pub trigger: bool,
    /// Floor plan whose place names the trigger looks for.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Only 127.0.0.1: nothing leaves the machine.
    #[arg(long)]
    pub localhost_only: bool,
    /// Reliable QoS for the camera topic (default: best-effort sensor data).
    #[arg(long)]
    pub reliable: bool,
}

pub fn run(command: RosCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match command {
        RosCommand::Mission(args) => super::ros_mission::run(*args, quiet),
        RosCommand::Goto(args) => {
            if ![args.x, args.y, args.yaw_deg].iter().all(|v| v.is_finite()) {
                return Err(BadInput("--x, --y and --yaw-deg must be finite".into()).into());
            }
            let options =
                RosOptions::from_env(args.localhost_only).map_err(|e| BadInput(e.to_string()))?;
            let context = options.context()?;
            let mut node = signnav::ros::node(&context, "goto")?;
            signnav::ros::spawn_spinner(&mut node)?;
            let cancel_after = args
                .cancel_after_s
                .map(|s| signnav::limits::seconds("--cancel-after-s", s, 0.0, 3600.0))
                .transpose()
                .map_err(|e| BadInput(e.to_string()))?;
            let timeout = signnav::limits::seconds("--timeout-s", args.timeout_s, 0.1, 3600.0)
                .map_err(|e| BadInput(e.to_string()))?;
            let outcome = signnav::ros::navigate::send_goal_and_wait(
                &mut node,
                &args.action,
                [args.x, args.y, args.yaw_deg.to_radians()],
                &args.frame,
                cancel_after,
                timeout,
            )?;
            outln!("{}", serde_json::to_string(&outcome)?)?;
            Ok(
                if outcome.status == 4 || (outcome.canceled_by_us && outcome.status == 5) {
                    Outcome::Success
                } else {
                    Outcome::Failed
                },
            )
        }
        RosCommand::Watch(args) => {
            let mut options =
                RosOptions::from_env(args.localhost_only).map_err(|e| BadInput(e.to_string()))?;
            options.reliable_sensors = args.reliable;
            let trigger = if args.trigger {
                let places = super::map_place_names(args.map.as_deref())?;
                let ocr =
                    signnav::perception::ocr::OcrEngine::load(&signnav::onnx_runtime::models_dir())
                        .context("loading the OCR models")?;
                Some(signnav::perception::trigger::SignTrigger::new(ocr, places).streaming())
            } else {
                None
            };
            let settings = WatchSettings {
                image_topic: args.image_topic,
                decision_topic: args.decision_topic,
                frames: args.frames,
                timeout: signnav::limits::seconds("--timeout-s", args.timeout_s, 0.1, 86_400.0)
                    .map_err(|e| BadInput(e.to_string()))?,
                idle_timeout: signnav::limits::seconds(
                    "--idle-timeout-s",
                    args.idle_timeout_s,
                    0.1,
                    86_400.0,
                )
                .map_err(|e| BadInput(e.to_string()))?,
            };
            let summary = run_watch(&options, &settings, trigger).context("watching the camera")?;
            outln!("{}", serde_json::to_string(&summary)?)?;
            Ok(if summary.frames_received > 0 {
                Outcome::Success
            } else {
                Outcome::Failed
            })
        }
    }
}
