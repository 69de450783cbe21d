//! `signnav mission`: one simulated mission.

use super::run_files::RunFiles;
use super::run_streams::{
    close_mcap, mcap_sink, open_mcap, stream_mcap, stream_outputs, write_mcap, StreamErrors,
};
use super::{load_map, write_output, BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use imports::*;
use std::path::PathBuf;
use std::sync::Arc;

mod imports {
    pub use signnav::bt::default_tree;
    pub use signnav::floorplan::FloorPlan;
    pub use signnav::mission::{Mission, MissionConfig, MissionOutcome};
    pub use signnav::replay::{RecordingHeader, RECORDING_FORMAT, RECORDING_VERSION};
    pub use signnav::sim::perception::PerceptionKind;
    pub use signnav::sim::perception_models::perception_model;
    pub use signnav::sim::{SimConfig, SimWorld};
    pub use signnav::tree_xml::load_tree as load_tree_file;
}

#[derive(Args, Debug)]
pub struct MissionArgs {
    #[command(flatten)]
    pub place: super::shared_args::MapGoalArgs,
    #[command(flatten)]
    pub way: super::shared_args::WayFindingArgs,
    #[command(flatten)]
    pub outputs: super::shared_args::ReportArgs,
    /// Start route node id; default: the route node farthest from the goal.
    #[arg(long)]
    pub start: Option<i64>,
    /// Initial heading, degrees counter-clockwise from east; default: along the start
    /// node's first walkable edge.
    #[arg(long, allow_negative_numbers = true, value_parser = super::shared_args::degrees)]
    pub heading_deg: Option<f64>,
    /// Seed of every random draw (sensor noise, perception errors): the same seed gives the same mission.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How signs are read: oracle, recorded, noisy, noisy-uncalibrated, offline (the
    /// offline reader on the board as the camera would crop it; no network), vlm (needs
    /// --endpoint or a key), or rendered: camera frames are rendered and the real chain
    /// runs on them (OCR trigger, board detection, depth plane fit, crop), the crop parsed
    /// by --parser.
    #[arg(long, value_enum, default_value_t = PerceptionKind::Noisy)]
    pub perception: PerceptionKind,
    /// With --perception rendered: what parses the crops: vlm, offline (OCR, arrow and
    /// pictogram shapes, layout rules; no network), or oracle/recorded/noisy, which ignore
    /// the pixels. Default vlm.
    #[arg(long, value_enum)]
    pub parser: Option<PerceptionKind>,
    /// With noisy perception (or `--parser noisy`): the error model to read with, as
    /// `signnav eval calibrate --out FILE` writes it; default: the one calibrated on
    /// Gemini-2.0-Flash's released answers.
    #[arg(long)]
    pub perception_model: Option<PathBuf>,
    /// With --perception rendered: save every rendered frame (RGB, 16-bit depth in mm, a
    /// false-colour depth preview) and each crop sent to the parser in DIR (the folder
    /// flag is `--frames-dir` everywhere; `--frames` is the old name).
    #[arg(long = "frames-dir", alias = "frames")]
    pub frames: Option<PathBuf>,
    /// With --perception rendered: how the boards look: varied (each in its own style,
    /// seeded by its id) or classic (all white on dark blue, arrow before each line).
    #[arg(long, value_enum, default_value_t = signnav::sim::camera_render::BoardLook::Varied)]
    pub boards: signnav::sim::camera_render::BoardLook,
    #[command(flatten)]
    pub vlm: super::parse::VlmArgs,
    /// Stop after this much simulated time, seconds; the report says `timeout`.
    #[arg(long, default_value_t = 900.0, value_parser = super::shared_args::positive_seconds)]
    pub max_time_s: f64,
    /// Stop after this much wall-clock time, seconds (a slow VLM or camera cannot hold
    /// the run longer); the report says `wall_time_limit`.
    #[arg(long, default_value_t = 3600.0, value_parser = super::shared_args::positive_seconds)]
    pub max_wall_s: f64,
    /// Behaviour tree (JSON); default: trees/default.json (embedded).
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Write a JSON-lines tick log (tick, action, status, halted).
    #[arg(long)]
    pub tick_log: Option<PathBuf>,
    /// Record what the robot perceived and did, for `signnav replay`.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Write the robot's topo-semantic map (JSON).
    #[arg(long)]
    pub map_out: Option<PathBuf>,
    /// Simulated sensors: `noisy` (drifting odometry, noisy and missed openings, junctions
    /// driven through unnoticed, a trigger that misses, missed and misread door plates,
    /// tracker id switches), `laser` (openings from a ray-cast scan) or `ideal` (all
    /// exact, for comparison).
    #[arg(long, value_enum, default_value_t = signnav::sim::Sensors::Noisy)]
    pub sensors: signnav::sim::Sensors,
    /// Which doors carry plates: `rooms` (rooms' doors, some missing, stale or foreign;
    /// none for a wing, an area, an entrance or a lift), `all` (every place) or `off`.
    #[arg(long, value_enum, default_value_t = signnav::sim::plates::PlateModel::Rooms)]
    pub plates: signnav::sim::plates::PlateModel,
    /// A robot fault to meet (`sim::faults`): a corridor closed, a stalled drive, the
    /// sign reader or the camera out, an odometry slip.
    #[arg(long, value_enum)]
    pub fault: Option<signnav::sim::faults::RobotFaultKind>,
    /// When the fault strikes, seconds of simulated time.
    #[arg(long, default_value_t = 30.0, requires = "fault", value_parser = super::shared_args::seconds)]
    pub fault_at_s: f64,
}

pub fn run(args: MissionArgs, quiet: bool) -> anyhow::Result<Outcome> {
    // Claimed first: a signal while the map loads stops the run at its first tick.
    let stop = super::signals::stop_flag();
    RunFiles::new()
        .input("--map", args.place.map.as_deref())
        .input("--tree", args.tree.as_deref())
        .input("--perception-model", args.perception_model.as_deref())
        .output("--report", args.outputs.report.as_deref())
        .output("--render", args.outputs.render.as_deref())
        .output("--render-belief", args.outputs.render_belief.as_deref())
        .output("--mcap", args.outputs.mcap.as_deref())
        .output("--tick-log", args.tick_log.as_deref())
        .output("--record", args.record.as_deref())
        .output("--map-out", args.map_out.as_deref())
        .output_folder("--frames-dir", args.frames.as_deref())
        .check()?;
    let goal = args.place.goal()?;
    let loaded = load_map(args.place.map.as_deref())?;
    let plan = Arc::new(loaded.plan);
    let tree = match &args.tree {
        Some(path) => load_tree_file(path).map_err(|e| BadInput(e.to_string()))?,
        None => default_tree(),
    };
    if !(args.max_time_s.is_finite() && args.max_time_s > 0.0) {
        return Err(BadInput(format!(
            "--max-time-s must be a positive number of seconds, got {}",
            args.max_time_s
        ))
        .into());
    }
    let rendered = args.perception == PerceptionKind::Rendered;
    if rendered {
        super::refuse_unbuilt("--perception rendered", "onnx", cfg!(feature = "onnx"))?;
    }
    if !rendered && (args.parser.is_some() || args.frames.is_some()) {
        return Err(
            BadInput("--parser and --frames-dir go with --perception rendered".into()).into(),
        );
    }
    let parser = if rendered {
        args.parser.unwrap_or(PerceptionKind::Vlm)
    } else {
        args.perception
    };
    #[cfg(feature = "onnx")]
    if rendered || parser == PerceptionKind::Offline {
        super::require_ocr_models()?;
    }
    if parser == PerceptionKind::Rendered {
        return Err(BadInput(
            "--parser rendered: rendered is the camera; the parser is vlm, offline, oracle, \
             recorded, noisy or noisy-uncalibrated"
                .into(),
        )
        .into());
    }
    if rendered
        && parser == PerceptionKind::Vlm
        && args.vlm.endpoint.is_none()
        && args.vlm.vlm_config.is_none()
    {
        return Err(BadInput(
            "--perception rendered parses crops with a VLM: give --endpoint (a local server, \
             e.g. `signnav vlm-replay --map MAP`) or --parser offline|oracle|recorded|noisy"
                .into(),
        )
        .into());
    }
    let mut vlm_usage = None;
    let perception: Box<dyn signnav::sim::perception::PerceptionModel> =
        if parser == PerceptionKind::Vlm {
            let (model, usage) = args.vlm.perception(&plan.place_names())?;
            vlm_usage = Some(usage);
            model
        } else {
            let mut model = match &args.perception_model {
                Some(path) => noisy_model_from(path, parser)?,
                None => perception_model(parser).map_err(|e| BadInput(e.to_string()))?,
            };
            model.know_places(&plan.place_names());
            model
        };
    let goal_place =
        signnav::mission::resolve_goal(&plan, &goal).map_err(|e| BadInput(e.to_string()))?;
    if !quiet {
        report_goal_resolution(&plan, &goal, goal_place);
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
        None => signnav::mission::default_start(&plan, goal_place)
            .ok_or_else(|| BadInput(format!("goal {:?} cannot be reached from any node", goal)))?,
    };
    let heading_rad = match args.heading_deg {
        Some(h) if h.is_finite() => h.to_radians(),
        Some(h) => return Err(BadInput(format!("--heading-deg must be finite, got {h}")).into()),
        None => signnav::mission::default_heading_rad(&plan, start_node),
    };
    let mut config = MissionConfig::new(&goal, start_node);
    config.keep_belief_snapshots = args.outputs.render_belief.is_some();
    config.seed = args.seed;
    config.strategy = args.way.strategy;
    config.perception = if rendered {
        format!("rendered+{parser}")
    } else {
        args.perception.to_string()
    };
    config.max_time_s = args.max_time_s;
    if args.way.read_every_board {
        config.skip_boards_when_sure = signnav::mission::READ_EVERY_BOARD;
    }
    config.max_wall_s = Some(args.max_wall_s);
    config.start_yaw_deg = heading_rad.to_degrees();
    let mut sim_config = SimConfig {
        plates: args.plates,
        ..SimConfig::default()
    };
    args.sensors.apply(&mut sim_config);
    if !(args.fault_at_s.is_finite() && args.fault_at_s >= 0.0) {
        return Err(BadInput(format!(
            "--fault-at-s must be a time from 0 s, got {}",
            args.fault_at_s
        ))
        .into());
    }
    sim_config.fault = args.fault.map(|kind| signnav::sim::faults::RobotFault {
        kind,
        at_s: args.fault_at_s,
    });
    warn_when_the_time_limit_cannot_be_met(
        &plan,
        goal_place,
        start_node,
        sim_config.speed_mps,
        args.max_time_s,
    );
    let world = SimWorld::new(
        Arc::clone(&plan),
        sim_config,
        start_node,
        heading_rad,
        args.seed,
        perception,
    );
    #[cfg(feature = "onnx")]
    let world = if rendered {
        let places = plan.place_names();
        let camera = signnav::sim::rendered::RenderedCamera::new(
            &signnav::onnx_runtime::models_dir(),
            places,
            args.frames.clone(),
        )
        .context("setting up the rendered camera")?
        .with_board_look(args.boards);
        world.with_rendered_camera(camera)
    } else {
        world
    };
    let header = RecordingHeader {
        format: RECORDING_FORMAT.into(),
        version: RECORDING_VERSION,
        source: "sim".into(),
        map: plan.name.clone(),
        goal: goal.clone(),
        start_node_id: plan.nodes[start_node].id,
        start_known: true,
        seed: args.seed,
        strategy: args.way.strategy,
        perception: config.perception.clone(),
        max_time_s: config.max_time_s,
        dt_s: config.dt_s,
        success_radius_m: config.success_radius_m,
        start_yaw_deg: config.start_yaw_deg,
        skip_boards_when_sure: Some(config.skip_boards_when_sure),
        servo: (config.servo != signnav::servo::ServoOptions::default()).then_some(config.servo),
        camera: (config.intrinsics != signnav::camera::CameraIntrinsics::default())
            .then_some(config.intrinsics),
        tree: tree.clone(),
    };
    let stream_errors = StreamErrors::default();
    let mcap = open_mcap(&args.outputs, &plan, &header, &tree)?;
    let mut world = world;
    if let Some(shared) = &mcap {
        world.on_driver_tick(mcap_sink(
            shared,
            &stream_errors,
            |run, tick: &signnav::sim::DriverTick| {
                run.drivers(tick.t_s, tick.odometry, Some(tick.truth))
            },
        ));
        // A rendered camera's frames too (a world without one has none to give).
        let (frames, errors) = (Arc::clone(shared), Arc::clone(&stream_errors));
        world.on_camera_frame(move |rgb, depth_m| {
            write_mcap(&frames, &errors, |run| run.camera_frame(rgb, depth_m))
        });
    }
    let mut mission =
        Mission::new(Arc::clone(&plan), world, config).map_err(|e| BadInput(e.to_string()))?;
    if !quiet {
        mission.on_event(print_progress);
    }
    stream_outputs(
        &mut mission,
        args.record.as_deref().map(|p| (p, &header)),
        args.tick_log.as_deref(),
        &stream_errors,
    )?;
    stream_mcap(&mut mission, mcap.as_ref(), &stream_errors);
    mission.stop_when(stop);
    let (mut outcome, world) = mission.run_returning_world(&tree);
    outcome.report.vlm = vlm_usage.map(|u| u.snapshot());
    outcome.report.rendered = world.rendered_stats();
    close_mcap(
        mcap,
        &outcome,
        args.outputs.mcap.as_deref(),
        &stream_errors,
        quiet,
    );
    if let Some(path) = &args.map_out {
        std::fs::write(
            path,
            serde_json::to_string_pretty(&outcome.topomap.to_file())?,
        )
        .with_context(|| format!("writing {}", path.display()))?;
    }
    finish(
        &plan,
        outcome,
        &args.outputs.report,
        Pictures {
            mission: &args.outputs.render,
            belief: &args.outputs.render_belief,
        },
        &stream_errors,
        quiet,
    )
}

/// Noisy perception with the error model in `path` (`eval calibrate --out`).
fn noisy_model_from(
    path: &std::path::Path,
    parser: PerceptionKind,
) -> anyhow::Result<Box<dyn signnav::sim::perception::PerceptionModel>> {
    if parser != PerceptionKind::Noisy {
        return Err(BadInput(format!(
            "--perception-model is the error model of noisy perception, not of {parser}"
        ))
        .into());
    }
    let text =
        signnav::input_file::read_to_string(path, signnav::input_file::MAX_SETTINGS_FILE_BYTES)
            .map_err(|e| BadInput(format!("--perception-model {}: {e}", path.display())))?;
    let rates =
        signnav::sim::noisy_perception::NoiseRates::from_json(&text, &path.display().to_string())
            .map_err(|e| BadInput(e.to_string()))?;
    Ok(Box::new(signnav::sim::noisy_perception::NoisyPerception {
        rates,
    }))
}

/// The output paths of a run, checked before it starts: pictures (`--render`, `--plot`) must
/// be `.svg` or `.png`, every path must be writable.
/// The mission's pictures (the paths were refused up front in a build without `plots`).
#[cfg(feature = "plots")]
fn draw_pictures(
    plan: &FloorPlan,
    outcome: &MissionOutcome,
    pictures: Pictures<'_>,
) -> anyhow::Result<()> {
    let r = &outcome.report;
    if let Some(path) = pictures.mission {
        signnav::render::render_mission(plan, r, &outcome.observations, path)
            .with_context(|| format!("rendering {}", path.display()))?;
    }
    if let Some(path) = pictures.belief {
        signnav::render::belief::render_belief(
            plan,
            r,
            &outcome.belief_snapshots,
            &outcome.topomap,
            path,
        )
        .with_context(|| format!("rendering {}", path.display()))?;
    }
    Ok(())
}

#[cfg(not(feature = "plots"))]
fn draw_pictures(_: &FloorPlan, _: &MissionOutcome, _: Pictures<'_>) -> anyhow::Result<()> {
    Ok(())
}

/// Writes what a finished mission produced (the report, the picture; recording and tick
/// log were streamed); shared by `mission`, `replay` and `ros mission`.
/// The pictures a run was asked for (`--render`, `--render-belief`).
#[cfg_attr(not(feature = "plots"), allow(dead_code))] // drawn only with `plots`
pub(crate) struct Pictures<'a> {
    pub mission: &'a Option<PathBuf>,
    pub belief: &'a Option<PathBuf>,
}

pub(crate) fn finish(
    plan: &FloorPlan,
    outcome: MissionOutcome,
    report: &Option<PathBuf>,
    pictures: Pictures<'_>,
    stream_errors: &StreamErrors,
    quiet: bool,
) -> anyhow::Result<Outcome> {
    let r = &outcome.report;
    if let Some(path) = report {
        write_output(path, &serde_json::to_string_pretty(r)?)?;
    }
    draw_pictures(plan, &outcome, pictures)?;
    if !quiet {
        let scored = if r.judged_by_robot {
            "no truth from the world: the robot judged its own arrival, so no SPL".to_string()
        } else if r.start_unknown {
            "start unknown, so no SPL".to_string()
        } else {
            format!("shortest {:.1} m, SPL {:.2}", r.shortest_path_m, r.spl)
        };
        eprintln!(
            "{}: {} after {:.1} s, path {:.1} m ({scored}), {} sign{} read",
            if r.success { "success" } else { "failure" },
            r.stop_reason,
            r.sim_time_s,
            r.path_length_m,
            r.signs_read,
            if r.signs_read == 1 { "" } else { "s" }
        );
        // A reader that never answered is no success of the reader's: say so at the end.
        if let Some(vlm) = r.vlm.as_ref().filter(|v| v.requests > 0) {
            let answered = vlm.requests.saturating_sub(vlm.failed_requests);
            if answered == 0 || vlm.circuit_open_skips > 0 {
                eprintln!(
                    "note: the sign reader ({} {}) answered {answered} of {} requests{}; the \
                     mission went on without what it did not read",
                    vlm.api,
                    vlm.model,
                    vlm.requests,
                    if vlm.circuit_open_skips > 0 {
                        format!(
                            ", and {} signs were skipped while its circuit breaker was open",
                            vlm.circuit_open_skips
                        )
                    } else {
                        String::new()
                    }
                );
            }
        }
    }
    if let Some(e) = stream_errors.lock().ok().and_then(|mut e| e.take()) {
        anyhow::bail!("{e}");
    }
    Ok(if r.success {
        Outcome::Success
    } else {
        Outcome::Failed
    })
}

/// Warns before the run when even the shortest way at top speed takes longer than the
/// time limit: the mission would only time out.
fn warn_when_the_time_limit_cannot_be_met(
    plan: &FloorPlan,
    goal_place: usize,
    start_node: usize,
    speed_mps: f64,
    max_time_s: f64,
) {
    let shortest_m = plan.travel_distances_to(&plan.namesake_access_nodes(goal_place))[start_node];
    let least_s = shortest_m / speed_mps.max(1e-9);
    if least_s.is_finite() && least_s > max_time_s {
        eprintln!(
            "warning: the shortest way to {:?} is {shortest_m:.0} m, at least {least_s:.0} s at \
             {speed_mps} m/s: --max-time-s {max_time_s} cannot be met (give --max-time-s {})",
            plan.places[goal_place].name,
            (least_s * 3.0 / 100.0).ceil() * 100.0
        );
    }
}

/// Says what a goal name resolved to when it was not an exact name, and when several
/// places share the name (any of them is the goal: the robot goes to the nearest).
fn report_goal_resolution(plan: &FloorPlan, goal: &str, place: usize) {
    let name = &plan.places[place].name;
    let key = signnav::cue::normalize_place_name(name);
    if signnav::cue::normalize_place_name(goal) != key {
        // Say how it matched, as `resolve_goal` tried: a name or alias like it, the one
        // name beginning so, a kind of place, or a room number.
        let p = &plan.places[place];
        let (best, spelt) = std::iter::once(name)
            .chain(&p.aliases)
            .map(|n| (signnav::cue::place_name_similarity(goal, n), n))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap_or((0.0, name));
        let goal_key = signnav::cue::normalize_place_name(goal);
        let why = if best >= signnav::cue::PLACE_MATCH_THRESHOLD {
            if spelt == name {
                format!("spelt like it: similarity {best:.2}")
            } else {
                format!("its other name {spelt:?}, similarity {best:.2}")
            }
        } else if std::iter::once(name)
            .chain(&p.aliases)
            .any(|n| signnav::cue::normalize_place_name(n).starts_with(&goal_key))
        {
            "the only place whose name begins so".to_string()
        } else if let Some(category) = &p.category {
            format!("the {category} of this plan")
        } else {
            "by its room number".to_string()
        };
        eprintln!("goal {goal:?} resolved to {name:?} ({why})");
    }
    let same = plan
        .places
        .iter()
        .filter(|p| signnav::cue::normalize_place_name(&p.name) == key)
        .count();
    if same > 1 {
        eprintln!("note: {same} places are named {name:?}; any of them is the goal");
    }
}

pub(crate) fn print_progress(e: &signnav::mission::report::MissionEvent) {
    use signnav::mission::report::EventKind as K;
    // Not every sighting, belief change and halt: those are in the report.
    if !matches!(e.kind, K::SignSeen | K::Belief | K::Halted) {
        eprintln!("[{:>7.1} s] {:<12} {}", e.t_s, e.kind, e.detail);
    }
}
