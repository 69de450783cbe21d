//! `signnav ros mission`: the behaviour tree and topo-semantic map driving a robot over
//! ROS 2 (see `ros::robot_world`). Prints the mission report like `signnav mission`.

use super::{load_map, BadInput, Outcome};
use crate::bt::{default_tree, load_tree_file};
use crate::mission::{Mission, MissionConfig, Strategy};
use crate::replay::{RecordingHeader, RECORDING_FORMAT, RECORDING_VERSION};
use crate::ros::msgs::{Header, Pose, PoseStamped, Quaternion, Vector3};
use crate::ros::robot_world::{GoalFrame, RosWorld, RosWorldSettings};
use crate::ros::RosOptions;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Args, Debug)]
pub struct RosMissionArgs {
    /// Floor plan (GeoJSON); default: the embedded hospital.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// The place to go to, as a sign would name it.
    #[arg(long, default_value = "Tower B")]
    pub goal: String,
    /// Route node id the robot starts at; default: the first route node (as `sim-robot`).
    #[arg(long)]
    pub start: Option<i64>,
    /// The robot's heading at the start, degrees counter-clockwise from the map's east.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub heading_deg: f64,
    /// What parses the camera crops: vlm (default; needs --endpoint or a key), or
    /// oracle/recorded/noisy, which read the floor-plan sign a tracked board matches.
    #[arg(long, default_value = "vlm")]
    pub parser: String,
    #[command(flatten)]
    pub vlm: super::parse::VlmArgs,
    #[arg(long, value_enum, default_value_t = Strategy::Signs)]
    pub strategy: Strategy,
    /// Frame of the NavigateToPose goals: odom (no localizer needed) or map (a Nav2 stack
    /// localizing in a map aligned with the floor plan).
    #[arg(long, value_enum, default_value_t = GoalFrame::Odom)]
    pub goal_frame: GoalFrame,
    #[arg(long, default_value_t = 600.0)]
    pub max_time_s: f64,
    /// Camera height above the floor, metres (the camera looks level along base_link x).
    #[arg(long, default_value_t = 1.2)]
    pub camera_height_m: f64,
    /// Top speed of the servo moves (Twist), m/s.
    #[arg(long, default_value_t = 0.5)]
    pub servo_speed_mps: f64,
    /// Wait this long for the first odometry and camera frame.
    #[arg(long, default_value_t = 30.0)]
    pub sensor_timeout_s: f64,
    /// Behaviour tree (JSON); default: trees/default.json (embedded).
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Write the report (JSON) to FILE, or `-` for stdout.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Draw the floor plan, signs, trajectory and readings (.svg or .png).
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Record what the robot perceived and did, for `signnav replay` offline.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Save each crop sent to the parser in DIR.
    #[arg(long)]
    pub crops: Option<PathBuf>,
    /// Only 127.0.0.1: nothing leaves the machine.
    #[arg(long)]
    pub localhost_only: bool,
    /// Reliable QoS for the camera topics (default: best-effort sensor data).
    #[arg(long)]
    pub reliable: bool,
    #[command(flatten)]
    pub topics: super::ros::RobotTopics,
    #[arg(long, default_value = "/navigate_to_pose")]
    pub action: String,
}

pub fn run(args: RosMissionArgs, quiet: bool) -> anyhow::Result<Outcome> {
    let loaded = load_map(args.map.as_deref())?;
    let plan = Arc::new(loaded.plan);
    let tree = match &args.tree {
        Some(path) => load_tree_file(path).map_err(|e| BadInput(e.to_string()))?,
        None => default_tree(),
    };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(args.max_time_s)
        && positive(args.servo_speed_mps)
        && positive(args.sensor_timeout_s)
        && args.camera_height_m.is_finite()
        && args.heading_deg.is_finite())
    {
        return Err(BadInput(
            "--max-time-s, --servo-speed-mps and --sensor-timeout-s must be positive, \
             --camera-height-m and --heading-deg finite"
                .into(),
        )
        .into());
    }
    let start_node = match args.start {
        Some(id) => plan
            .node_index(id)
            .filter(|&n| plan.is_route_node(n))
            .ok_or_else(|| {
                BadInput(format!(
                    "--start {id}: no route node with that id in {}",
                    loaded.label
                ))
            })?,
        None => (0..plan.nodes.len())
            .find(|&n| plan.is_route_node(n))
            .ok_or_else(|| BadInput("the floor plan has no route node".into()))?,
    };
    crate::mission::resolve_goal(&plan, &args.goal).map_err(|e| BadInput(e.to_string()))?;
    let mut vlm_usage = None;
    let perception: Box<dyn crate::sim::perception::PerceptionModel> = if args.parser == "vlm" {
        let reader = args.vlm.reader()?;
        vlm_usage = Some(reader.usage());
        Box::new(crate::sim::perception::VlmPerception {
            prompt: args.vlm.prompt()?.fill(&plan.place_names()),
            reader,
            crop_width_px: 640,
        })
    } else {
        crate::sim::perception::perception_by_name(&args.parser).map_err(BadInput)?
    };
    if let Some(dir) = &args.crops {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let ocr = crate::perception::ocr::OcrEngine::load(&crate::onnx_runtime::models_dir())
        .context("loading the OCR models")?;
    let trigger = crate::perception::trigger::SignTrigger::new(ocr, plan.place_names());
    let mut options =
        RosOptions::from_env(args.localhost_only).map_err(|e| BadInput(e.to_string()))?;
    options.reliable_sensors = args.reliable;
    let mut settings = RosWorldSettings::new(start_node, args.heading_deg.to_radians());
    settings.image_topic = args.topics.image_topic.clone();
    settings.depth_topic = args.topics.depth_topic.clone();
    settings.info_topic = args.topics.info_topic.clone();
    settings.odom_topic = args.topics.odom_topic.clone();
    settings.scan_topic = args.topics.scan_topic.clone();
    settings.cmd_vel_topic = args.topics.cmd_vel_topic.clone();
    settings.action = args.action.clone();
    settings.goal_frame = args.goal_frame;
    settings.camera_height_m = args.camera_height_m;
    settings.servo_speed_mps = args.servo_speed_mps;
    settings.sensor_timeout =
        crate::limits::seconds("--sensor-timeout-s", args.sensor_timeout_s, 0.0, 3600.0)
            .map_err(|e| BadInput(e.to_string()))?;
    settings.crops_dir = args.crops.clone();
    let mut config = MissionConfig::new(&args.goal, start_node);
    config.strategy = args.strategy;
    config.perception = format!("ros+{}", args.parser);
    config.max_time_s = args.max_time_s;
    config.record = args.record.is_some();
    if !quiet {
        eprintln!(
            "ros mission: ROS domain {}{}, waiting for {} and {}",
            options.domain_id,
            if options.localhost_only {
                " (localhost only)"
            } else {
                ""
            },
            settings.odom_topic,
            settings.image_topic
        );
    }
    let mut world = RosWorld::connect(
        Arc::clone(&plan),
        &options,
        settings,
        trigger,
        perception,
        config.dt_s,
    )
    .context("connecting to the robot")?;
    let events = world.event_publisher()?;
    let beliefs = world.belief_publisher()?;
    let header = RecordingHeader {
        format: RECORDING_FORMAT.into(),
        version: RECORDING_VERSION,
        source: "ros".into(),
        map: plan.name.clone(),
        goal: args.goal.clone(),
        start_node_id: plan.nodes[start_node].id,
        seed: 0,
        strategy: args.strategy,
        perception: config.perception.clone(),
        max_time_s: config.max_time_s,
        dt_s: config.dt_s,
        success_radius_m: config.success_radius_m,
        start_yaw_deg: config.start_yaw_deg,
        tree: tree.clone(),
    };
    let mut mission =
        Mission::new(Arc::clone(&plan), world, config).map_err(|e| BadInput(e.to_string()))?;
    mission.on_event(move |e| {
        if !quiet {
            super::mission::print_progress(e);
        }
        if let Ok(json) = serde_json::to_string(e) {
            let _ = events.publish(json);
        }
    });
    let nodes: Vec<(i64, f64, f64)> = plan.nodes.iter().map(|n| (n.id, n.x_m, n.y_m)).collect();
    mission.on_belief(move |sample| {
        let Some(&(_, x, y)) = nodes.iter().find(|(id, _, _)| *id == sample.top_node) else {
            return;
        };
        let _ = beliefs.publish(PoseStamped {
            header: Header {
                stamp: crate::ros::sim_robot::wall_stamp(),
                frame_id: "map".into(),
            },
            pose: Pose {
                position: Vector3 { x, y, z: 0.0 },
                orientation: Quaternion::from_yaw(sample.yaw_deg.to_radians()),
            },
        });
    });
    let stream_errors = super::mission::StreamErrors::default();
    super::mission::stream_outputs(
        &mut mission,
        args.record.as_deref().map(|p| (p, &header)),
        None,
        &stream_errors,
    )?;
    mission.stop_when(super::stop_on_signal());
    let (mut outcome, mut world) = mission.run_returning_world(&tree);
    world.stop();
    outcome.report.vlm = vlm_usage.map(|u| u.snapshot());
    outcome.report.ros = Some(serde_json::to_value(world.stats())?);
    // The process ends next: leave the DDS entities to the exit instead of tearing them
    // down one by one (RustDDS logs an error for each reader and writer it removes after
    // its event loop has stopped).
    std::mem::forget(world);
    super::mission::finish(
        &plan,
        outcome,
        &args.report,
        &args.render,
        &stream_errors,
        quiet,
    )
}
