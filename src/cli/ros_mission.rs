//! `signnav ros mission`: the behaviour tree and topo-semantic map driving a robot over
//! ROS 2 (see `ros::robot_world`). Prints the mission report like `signnav mission`.
//!
//! The mission is not told where the robot starts: the floor plan reaches only the
//! core's belief, which localizes from what the robot reads and senses.

use super::{load_map, BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::bt::default_tree;
use signnav::mission::{Mission, MissionConfig, Strategy};
use signnav::replay::{RecordingHeader, RECORDING_FORMAT, RECORDING_VERSION};
use signnav::ros::robot_world::{RosWorld, RosWorldSettings};
use signnav::ros::RosOptions;
use signnav::sim::perception::PerceptionKind;
use signnav::tree_xml::load_tree as load_tree_file;
use std::path::PathBuf;
use std::sync::Arc;

/// Share of the image kept clear around a board at the servo's viewpoint on a robot (the
/// simulator's is 0.05): the board fills about 70% of the frame's width.
const ROBOT_SERVO_MARGIN: f64 = 0.15;

#[derive(Args, Debug)]
pub struct RosMissionArgs {
    #[command(flatten)]
    pub place: super::shared_args::MapGoalArgs,
    #[command(flatten)]
    pub way: super::shared_args::WayFindingArgs,
    #[command(flatten)]
    pub outputs: super::shared_args::ReportArgs,
    /// What parses the camera crops: offline (OCR, arrow and pictogram shapes, layout
    /// rules, on this machine with no network) or vlm (a VLM endpoint, or a `signnav
    /// vlm-replay` server answering by the crop's content). The robot reads pixels: the
    /// parsers that look up the floor plan's sign (oracle, recorded, noisy) are
    /// simulator-only.
    #[arg(long, value_enum, default_value_t = PerceptionKind::Vlm)]
    pub parser: PerceptionKind,
    #[command(flatten)]
    pub vlm: super::parse::VlmArgs,
    /// Stop after this many seconds of the robot's time; the report says `timeout`.
    #[arg(long, default_value_t = 600.0, value_parser = super::shared_args::positive_seconds)]
    pub max_time_s: f64,
    /// Camera height above the floor, metres (the camera looks level along base_link x).
    #[arg(long, default_value_t = 1.2, value_parser = super::shared_args::positive_metres)]
    pub camera_height_m: f64,
    /// Top speed along corridors (Twist), m/s.
    #[arg(long, default_value_t = 0.8, value_parser = super::shared_args::speed_mps)]
    pub corridor_speed_mps: f64,
    /// Top speed of the servo moves (Twist), m/s.
    #[arg(long, default_value_t = 0.5, value_parser = super::shared_args::speed_mps)]
    pub servo_speed_mps: f64,
    /// Wait this long for the first odometry and camera frame.
    #[arg(long, default_value_t = 30.0, value_parser = super::shared_args::positive_seconds)]
    pub sensor_timeout_s: f64,
    /// Behaviour tree (JSON); default: trees/default.json (embedded).
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Record what the robot perceived and did, for `signnav replay` offline.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Save each crop sent to the parser in DIR, and the frame from each reading
    /// viewpoint that did not show its board whole (detected boards outlined).
    #[arg(long)]
    pub crops: Option<PathBuf>,
    /// Only 127.0.0.1: nothing leaves the machine.
    #[arg(long)]
    pub localhost_only: bool,
    /// Reliable QoS for the camera topics (default: best-effort sensor data).
    #[arg(long)]
    pub reliable: bool,
    #[command(flatten)]
    pub topics: super::shared_args::RobotTopics,
}

pub fn run(args: RosMissionArgs, quiet: bool) -> anyhow::Result<Outcome> {
    // The trigger and the offline reader run on the OCR.
    super::require_ocr_models()?;
    // Claimed first: a signal while the map loads stops the run at its first tick.
    let stop = super::signals::stop_flag();
    super::run_files::RunFiles::new()
        .input("--map", args.place.map.as_deref())
        .input("--tree", args.tree.as_deref())
        .output("--report", args.outputs.report.as_deref())
        .output("--render", args.outputs.render.as_deref())
        .output("--render-belief", args.outputs.render_belief.as_deref())
        .output("--mcap", args.outputs.mcap.as_deref())
        .output("--record", args.record.as_deref())
        .output_folder("--crops", args.crops.as_deref())
        .check()?;
    let goal = args.place.goal()?;
    let loaded = load_map(args.place.map.as_deref())?;
    let plan = Arc::new(loaded.plan);
    let tree = match &args.tree {
        Some(path) => load_tree_file(path).map_err(|e| BadInput(e.to_string()))?,
        None => default_tree(),
    };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(args.max_time_s)
        && positive(args.servo_speed_mps)
        && positive(args.corridor_speed_mps)
        && positive(args.sensor_timeout_s)
        && args.camera_height_m.is_finite())
    {
        return Err(BadInput(
            "--max-time-s, --servo-speed-mps, --corridor-speed-mps and --sensor-timeout-s \
             must be positive, --camera-height-m finite"
                .into(),
        )
        .into());
    }
    if args.corridor_speed_mps > 3.0 || args.servo_speed_mps > 3.0 {
        return Err(
            BadInput("--corridor-speed-mps and --servo-speed-mps are at most 3".into()).into(),
        );
    }
    // The mission needs some route node to stand for the (unknown) start in its
    // bookkeeping; nothing decides by it (`start_known` is false).
    let placeholder_start = (0..plan.nodes.len())
        .find(|&n| plan.is_route_node(n))
        .ok_or_else(|| BadInput(format!("{} has no route node", loaded.label)))?;
    signnav::mission::resolve_goal(&plan, &goal).map_err(|e| BadInput(e.to_string()))?;
    if args.way.strategy == Strategy::Oracle {
        return Err(BadInput(
            "--strategy oracle is told where the robot starts, and a ROS mission is not: \
             use signs, mapless or explore"
                .into(),
        )
        .into());
    }
    if !args.parser.reads_pixels() {
        return Err(BadInput(format!(
            "--parser {}: a ROS mission reads each crop from its pixels, so the parser is \
             offline (on this machine, no network) or vlm (a VLM endpoint, or `signnav \
             vlm-replay` for recorded answers); oracle, recorded and noisy look up the floor \
             plan's sign and run only in the simulator",
            args.parser
        ))
        .into());
    }
    let (perception, vlm_usage): (Box<dyn signnav::sim::perception::PerceptionModel>, _) =
        if args.parser == PerceptionKind::Offline {
            let model =
                signnav::sim::offline_perception::OfflinePerception::load(plan.place_names())
                    .map_err(|e| anyhow::anyhow!(e))?;
            (Box::new(model), None)
        } else {
            let (model, usage) = args.vlm.perception(&plan.place_names())?;
            (model, Some(usage))
        };
    if let Some(dir) = &args.crops {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let ocr = signnav::perception::ocr::OcrEngine::load(&signnav::onnx_runtime::models_dir())
        .context("loading the OCR models")?;
    let trigger =
        signnav::perception::trigger::SignTrigger::new(ocr, plan.place_names()).streaming();
    let mut options =
        RosOptions::from_env(args.localhost_only).map_err(|e| BadInput(e.to_string()))?;
    options.reliable_sensors = args.reliable;
    let settings = RosWorldSettings {
        image_topic: args.topics.image_topic.clone(),
        depth_topic: args.topics.depth_topic.clone(),
        info_topic: args.topics.info_topic.clone(),
        odom_topic: args.topics.odom_topic.clone(),
        scan_topic: args.topics.scan_topic.clone(),
        cmd_vel_topic: args.topics.cmd_vel_topic.clone(),
        camera_height_m: args.camera_height_m,
        servo_speed_mps: args.servo_speed_mps,
        corridor_speed_mps: args.corridor_speed_mps,
        sensor_timeout: signnav::limits::seconds(
            "--sensor-timeout-s",
            args.sensor_timeout_s,
            0.0,
            3600.0,
        )
        .map_err(|e| BadInput(e.to_string()))?,
        crops_dir: args.crops.clone(),
        ..RosWorldSettings::default()
    };
    let mut config = MissionConfig::new(&goal, placeholder_start);
    config.keep_belief_snapshots = args.outputs.render_belief.is_some();
    config.start_known = false;
    config.strategy = args.way.strategy;
    config.perception = format!("ros+{}", args.parser);
    config.max_time_s = args.max_time_s;
    // The viewpoint is worked out for the robot's own camera height, and with a wider
    // margin than in simulation: a robot parks a few centimetres and degrees off its goal,
    // and a board framed edge to edge is then cut by the frame (and read as another
    // sign) or not detected at all.
    config.servo.camera_height_m = args.camera_height_m;
    config.servo.margin_fraction = ROBOT_SERVO_MARGIN;
    // On a robot the limit is wall time too: a tick that waits for a frame, a scan or the
    // reader lasts longer than its `dt_s`, so the tick count runs behind the clock.
    config.max_wall_s = Some(args.max_time_s);
    if args.way.read_every_board {
        config.skip_boards_when_sure = signnav::mission::READ_EVERY_BOARD;
    }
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
    let sensor_timeout = settings.sensor_timeout;
    let mut world = RosWorld::connect(&options, settings, trigger, perception, config.dt_s)
        .context("connecting to the robot")?;
    // The viewpoints are worked out for the robot's own camera, as its camera_info says.
    match world.camera_intrinsics_within(sensor_timeout) {
        Some(camera) => config.intrinsics = camera,
        None => tracing::warn!(
            "no camera_info on {} within {} s: viewpoints are worked out for a 640x480 \
             camera with a 90 degree field of view",
            world.info_topic(),
            args.sensor_timeout_s
        ),
    }
    let events = world.event_publisher()?;
    let live = super::ros_live::LiveView::new(&mut world, Arc::clone(&plan), config.dt_s)?;
    let header = RecordingHeader {
        format: RECORDING_FORMAT.into(),
        version: RECORDING_VERSION,
        source: "ros".into(),
        map: plan.name.clone(),
        goal: goal.clone(),
        start_node_id: plan.nodes[placeholder_start].id,
        start_known: false,
        seed: 0,
        strategy: args.way.strategy,
        perception: config.perception.clone(),
        max_time_s: config.max_time_s,
        dt_s: config.dt_s,
        success_radius_m: config.success_radius_m,
        start_yaw_deg: config.start_yaw_deg,
        skip_boards_when_sure: Some(config.skip_boards_when_sure),
        servo: Some(config.servo),
        camera: Some(config.intrinsics),
        tree: tree.clone(),
    };
    let dt_s = config.dt_s;
    let stream_errors = super::run_streams::StreamErrors::default();
    let mcap = super::run_streams::open_mcap(&args.outputs, &plan, &header, &tree)?;
    if let Some(shared) = &mcap {
        use signnav::ros::robot_world::RobotSensor;
        let (shared, errors) = (Arc::clone(shared), Arc::clone(&stream_errors));
        world.on_sensors(move |sensor| {
            super::run_streams::write_mcap(&shared, &errors, |run| match sensor {
                RobotSensor::Odometry(pose) => run.robot_odometry(pose),
                RobotSensor::Scan(scan) => run.robot_scan(scan),
                RobotSensor::Image(image) => run.robot_image(image),
                RobotSensor::Depth(depth) => run.robot_depth(depth),
            })
        });
    }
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
    super::ros_live::attach(&mut mission, live, dt_s);
    super::run_streams::stream_outputs(
        &mut mission,
        args.record.as_deref().map(|p| (p, &header)),
        None,
        &stream_errors,
    )?;
    super::run_streams::stream_mcap(&mut mission, mcap.as_ref(), &stream_errors);
    mission.stop_when(stop);
    let (mut outcome, mut world) = mission.run_returning_world(&tree);
    world.stop();
    outcome.report.vlm = vlm_usage.map(|u| u.snapshot());
    let stats = world.stats();
    if !quiet {
        if let (Some(median), Some(p99)) = (stats.cpu_ms_per_tick_median, stats.cpu_ms_per_tick_p99)
        {
            eprintln!(
                "ros mission: the node's CPU a tick of {:.0} ms: median {median:.1} ms, p99 {p99:.1} ms ({:.1} s in all, over {:.1} s of wall time)",
                dt_s * 1e3,
                stats.cpu_s,
                stats.wall_s
            );
        }
    }
    outcome.report.ros = Some(serde_json::to_value(stats)?);
    super::run_streams::close_mcap(
        mcap,
        &outcome,
        args.outputs.mcap.as_deref(),
        &stream_errors,
        quiet,
    );
    // The process ends next: leave the DDS entities to the exit instead of tearing them
    // down one by one (RustDDS logs an error for each reader and writer it removes after
    // its event loop has stopped).
    std::mem::forget(world);
    super::mission::finish(
        &plan,
        outcome,
        &args.outputs.report,
        super::mission::Pictures {
            mission: &args.outputs.render,
            belief: &args.outputs.render_belief,
        },
        &stream_errors,
        quiet,
    )
}
