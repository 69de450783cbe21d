//! `signnav sim-robot`: the simulator as a ROS 2 robot (see `ros::sim_robot`).

use crate::cli::stdout::outln;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::ros::sim_robot::{run as run_robot, SimRobotSettings};
use signnav::ros::RosOptions;
use signnav::sim::camera_render::CameraPose;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SimRobotArgs {
    /// Floor plan; default: the embedded hospital.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Start route node id; default, as for `mission`: the route node farthest from
    /// `--goal` (the first route node without one).
    #[arg(long)]
    pub start: Option<i64>,
    /// Initial heading, degrees counter-clockwise from east; default, as for `mission`:
    /// along the start's first walkable edge.
    #[arg(long, allow_hyphen_values = true, value_parser = super::shared_args::degrees)]
    pub heading_deg: Option<f64>,
    /// The robot's rate: odometry, scans and (see --camera-every) camera frames.
    #[arg(long, default_value_t = 10.0, value_parser = super::shared_args::rate_hz)]
    pub rate_hz: f64,
    /// Publish the camera (image, depth, camera_info) on every Nth tick only: a fine
    /// camera costs the renderer and the mission's decoding per frame, and a robot's
    /// camera often runs slower than its odometry.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub camera_every: u64,
    /// Stop after N ticks.
    #[arg(long)]
    pub frames: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, default_value_t = 3600.0, value_parser = super::shared_args::positive_seconds)]
    pub duration_s: f64,
    /// Only 127.0.0.1: nothing leaves the machine.
    #[arg(long)]
    pub localhost_only: bool,
    /// Reliable QoS for the camera topics (default: best-effort sensor data).
    #[arg(long)]
    pub reliable: bool,
    /// Wait up to this long for a camera subscriber before the first frame.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::seconds)]
    pub wait_for_subscriber_s: f64,
    /// A place the mission is sent to: the summary then says how far from it the robot
    /// ended and whether it is there (success judged by the world, not by the mission).
    #[arg(long)]
    pub goal: Option<String>,
    /// The robot is at the goal when it ends this close to the place (metres, same level).
    #[arg(long, default_value_t = 1.5, value_parser = super::shared_args::positive_metres)]
    pub goal_radius_m: f64,
    /// Which doors carry plates in the camera frames, as in `mission --plates`: `rooms`
    /// (rooms' doors, some missing, stale or foreign; none for a wing, an area, an
    /// entrance or a lift), `all` (every place) or `off` (a mission then arrives on its
    /// belief alone).
    #[arg(long, value_enum, default_value_t = signnav::sim::plates::PlateModel::Rooms)]
    pub plates: signnav::sim::plates::PlateModel,
    /// A robot fault to play: blocked-corridor (a fire door shut 3.5 m down the next
    /// corridor the robot drives off along, where there is a way around it), stall (twists
    /// ignored for 20 s), camera-outage (no frames for 10 s), odometry-slip (the odometry
    /// jumps 1 m and 20 degrees once). Repeat for
    /// several, each with its own --fault-at-s.
    #[arg(long, value_enum)]
    pub fault: Vec<signnav::sim::faults::RobotFaultKind>,
    /// When the fault strikes, seconds after the mission's first motion command (default
    /// 20); one for every --fault in the same order, or one for all of them.
    #[arg(long, value_parser = super::shared_args::seconds)]
    pub fault_at_s: Vec<f64>,
    /// Write where the robot truly is to FILE about once a second, for `--resume`.
    #[arg(long, value_name = "FILE")]
    pub state_file: Option<PathBuf>,
    /// Carry on from the state a stopped run wrote (`--state-file`): a driver restarted
    /// mid-mission, the robot where it was, the odometry starting afresh.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Camera image width, pixels (the depth image and camera_info follow).
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(64..=4096))]
    pub camera_width_px: u32,
    /// Camera image height, pixels.
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(48..=4096))]
    pub camera_height_px: u32,
    /// Camera horizontal field of view, degrees.
    #[arg(long, default_value_t = 90.0, value_parser = super::shared_args::field_of_view_deg)]
    pub camera_hfov_deg: f64,
    #[command(flatten)]
    pub topics: super::shared_args::RobotTopics,
}

/// Where the robot ended relative to the goal it was sent to.
#[derive(Debug, serde::Serialize)]
struct GoalJudgement {
    goal: String,
    /// Metres from the final pose to the place; `null` when it ended on another level.
    distance_m: Option<f64>,
    at_goal: bool,
    /// The shortest walkable path from the start to the goal, and the success weighted
    /// by path length (the world's truth: the mission is not told the start).
    shortest_path_m: f64,
    spl: f64,
}

pub fn run(args: SimRobotArgs, quiet: bool) -> anyhow::Result<Outcome> {
    // Claimed first: a signal while the map loads stops the run at its first tick.
    let stop = super::signals::stop_flag();
    // `--resume` may be the `--state-file` it goes on writing: not an overwritten input.
    super::run_files::RunFiles::new()
        .input("--map", args.map.as_deref())
        .output("--state-file", args.state_file.as_deref())
        .check()?;
    let plan = super::load_map(args.map.as_deref())?.plan;
    let goal = match &args.goal {
        Some(name) => {
            let place = signnav::mission::resolve_goal(&plan, name)
                .map_err(|e| BadInput(format!("--goal: {e}")))?;
            if !(args.goal_radius_m.is_finite() && args.goal_radius_m > 0.0) {
                return Err(BadInput("--goal-radius-m must be a positive number".into()).into());
            }
            Some(place)
        }
        None => None,
    };
    let node = match (args.start, goal) {
        (Some(id), _) => plan
            .node_index(id)
            .ok_or_else(|| BadInput(format!("--start {id}: no node with that id")))?,
        (None, Some(place)) => signnav::mission::default_start(&plan, place)
            .ok_or_else(|| BadInput("no route node reaches the goal".into()))?,
        (None, None) => (0..plan.nodes.len())
            .find(|&n| plan.is_route_node(n))
            .ok_or_else(|| BadInput("the floor plan has no route node".into()))?,
    };
    let goal_nodes = goal.map_or_else(Vec::new, |place| plan.namesake_access_nodes(place));
    let heading_rad = match args.heading_deg {
        Some(deg) if deg.is_finite() => deg.to_radians(),
        Some(_) => return Err(BadInput("--heading-deg must be a number".into()).into()),
        None => signnav::mission::default_heading_rad(&plan, node),
    };
    if !(args.rate_hz.is_finite() && args.rate_hz > 0.0 && args.duration_s > 0.0) {
        return Err(BadInput("--rate-hz and --duration-s must be positive".into()).into());
    }
    let resumed = match &args.resume {
        Some(path) => {
            let size = std::fs::metadata(path)
                .with_context(|| format!("--resume {}", path.display()))?
                .len();
            if size > 1 << 20 {
                return Err(BadInput(format!(
                    "--resume {}: {size} bytes is no robot state (at most 1 MiB)",
                    path.display()
                ))
                .into());
            }
            let text = signnav::input_file::read_to_string(
                path,
                signnav::input_file::MAX_SETTINGS_FILE_BYTES,
            )
            .with_context(|| format!("--resume {}", path.display()))?;
            let state: signnav::ros::sim_robot::SimRobotState = serde_json::from_str(&text)
                .map_err(|e| BadInput(format!("--resume {}: {e}", path.display())))?;
            let finite = state.pose_map.iter().all(|v| v.is_finite()) && state.driven_m >= 0.0;
            if !finite || plan.node_index(state.start_node_id).is_none() {
                return Err(BadInput(format!(
                    "--resume {}: not a state of a robot on this floor plan",
                    path.display()
                ))
                .into());
            }
            Some(state)
        }
        None => None,
    };
    // The judge's shortest path starts where the robot first started.
    let node = match &resumed {
        Some(state) => plan.node_index(state.start_node_id).unwrap_or(node),
        None => node,
    };
    let faults = robot_faults(&args.fault, &args.fault_at_s)?;
    let n = &plan.nodes[node];
    let mut options =
        RosOptions::from_env(args.localhost_only).map_err(|e| BadInput(e.to_string()))?;
    options.reliable_sensors = args.reliable;
    if !(10.0..=170.0).contains(&args.camera_hfov_deg) {
        return Err(BadInput(format!(
            "--camera-hfov-deg {} is not between 10 and 170 degrees",
            args.camera_hfov_deg
        ))
        .into());
    }
    let settings = SimRobotSettings {
        camera: signnav::camera::CameraIntrinsics::from_hfov(
            args.camera_width_px,
            args.camera_height_px,
            args.camera_hfov_deg,
        ),
        rate_hz: args.rate_hz,
        camera_every: args.camera_every,
        frames: args.frames,
        duration: signnav::limits::seconds("--duration-s", args.duration_s, 0.001, 31_536_000.0)
            .map_err(|e| BadInput(e.to_string()))?,
        start: CameraPose {
            x_m: n.x_m,
            y_m: n.y_m,
            level: n.level,
            heading_rad,
            height_m: 1.2,
        },
        image_topic: args.topics.image_topic,
        depth_topic: args.topics.depth_topic,
        info_topic: args.topics.info_topic,
        odom_topic: args.topics.odom_topic,
        scan_topic: args.topics.scan_topic,
        cmd_vel_topic: args.topics.cmd_vel_topic,
        wait_for_subscriber: signnav::limits::seconds(
            "--wait-for-subscriber-s",
            args.wait_for_subscriber_s,
            0.0,
            600.0,
        )
        .map_err(|e| BadInput(e.to_string()))?,
        plates: args.plates,
        stop,
        faults,
        start_node_id: plan.nodes[node].id,
        state_file: args.state_file.clone(),
        resumed,
        goal_nodes,
    };
    if !quiet {
        eprintln!(
            "sim-robot: ROS domain {}{}, {} Hz on {}",
            options.domain_id,
            if options.localhost_only {
                " (localhost only)"
            } else {
                ""
            },
            settings.rate_hz,
            settings.image_topic
        );
    }
    let summary = run_robot(&plan, &options, &settings).context("running the simulated robot")?;
    let mut line = serde_json::to_value(&summary)?;
    if let (Some(place), Some(fields)) = (goal, line.as_object_mut()) {
        let p = &plan.places[place];
        let [x, y, _] = summary.final_pose_map;
        // Any place of the goal's name counts ("Toilets" on every floor).
        let distance_m = plan
            .namesake_access_nodes(place)
            .iter()
            .map(|&n| &plan.nodes[n])
            .filter(|at| at.level == summary.final_level)
            .map(|at| (x - at.x_m).hypot(y - at.y_m))
            .min_by(f64::total_cmp);
        let at_goal = distance_m.is_some_and(|d| d <= args.goal_radius_m);
        let shortest_path_m = plan.travel_distances_to(&plan.namesake_access_nodes(place))[node];
        let spl = signnav::mission::report::spl(at_goal, shortest_path_m, summary.driven_m);
        let judged = GoalJudgement {
            goal: p.name.clone(),
            distance_m,
            at_goal,
            shortest_path_m: (shortest_path_m * 1000.0).round() / 1000.0,
            spl: (spl * 1000.0).round() / 1000.0,
        };
        fields.insert("goal".into(), serde_json::to_value(judged)?);
    }
    outln!("{line}")?;
    Ok(Outcome::Success)
}

/// Each `--fault` with its `--fault-at-s` (the same order, or one time for all, or 20 s).
fn robot_faults(
    kinds: &[signnav::sim::faults::RobotFaultKind],
    at_s: &[f64],
) -> Result<Vec<signnav::sim::faults::RobotFault>, BadInput> {
    if !at_s.is_empty() && kinds.is_empty() {
        return Err(BadInput("--fault-at-s goes with --fault".into()));
    }
    if at_s.len() > 1 && at_s.len() != kinds.len() {
        return Err(BadInput(format!(
            "{} --fault and {} --fault-at-s: give one time for each fault, or one for all",
            kinds.len(),
            at_s.len()
        )));
    }
    if kinds.len() > 8 {
        return Err(BadInput(format!("{} faults: at most 8", kinds.len())));
    }
    let mut out = Vec::with_capacity(kinds.len());
    for (i, &kind) in kinds.iter().enumerate() {
        if !signnav::ros::sim_robot::SIM_ROBOT_FAULTS.contains(&kind) {
            return Err(BadInput(format!(
                "--fault {}: sim-robot plays stall, camera-outage and odometry-slip; \
                 the others are the simulator's (signnav mission --fault)",
                kind.name()
            )));
        }
        let t = at_s.get(i).or(at_s.first()).copied().unwrap_or(20.0);
        if !(t.is_finite() && t >= 0.0) {
            return Err(BadInput(format!(
                "--fault-at-s must be a number >= 0, got {t}"
            )));
        }
        out.push(signnav::sim::faults::RobotFault { kind, at_s: t });
    }
    Ok(out)
}
