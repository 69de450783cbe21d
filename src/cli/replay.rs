//! `signnav replay`: re-run the tree and map offline on a recording.

use super::mission::{finish, print_progress};
use super::run_streams::{close_mcap, open_mcap, stream_mcap, stream_outputs, StreamErrors};
use super::{load_map, BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::mission::{Mission, MissionConfig};
use signnav::replay::{Recording, ReplayWorld};
use signnav::tree_xml::load_tree as load_tree_file;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub outputs: super::shared_args::ReportArgs,
    /// A recording written by `signnav mission --record`.
    pub file: PathBuf,
    /// Floor plan; default: `maps/<name>.geojson` for the map named in the recording, or the
    /// embedded hospital.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Tree to replay instead of the recorded one.
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Write a JSON-lines tick log of the replay (tick, simulated time, action, status).
    #[arg(long)]
    pub tick_log: Option<PathBuf>,
}

pub fn run(args: ReplayArgs, quiet: bool) -> anyhow::Result<Outcome> {
    // Claimed first: a signal while the map loads stops the run at its first tick.
    let stop = super::signals::stop_flag();
    super::run_files::RunFiles::new()
        .input("RECORDING", Some(&args.file))
        .input("--map", args.map.as_deref())
        .input("--tree", args.tree.as_deref())
        .output("--report", args.outputs.report.as_deref())
        .output("--render", args.outputs.render.as_deref())
        .output("--render-belief", args.outputs.render_belief.as_deref())
        .output("--mcap", args.outputs.mcap.as_deref())
        .output("--tick-log", args.tick_log.as_deref())
        .check()?;
    let file = signnav::input_file::open(&args.file, u64::MAX)
        .map_err(|e| BadInput(format!("cannot open {}: {e}", args.file.display())))?;
    let recording = Recording::read_from(std::io::BufReader::new(file))
        .map_err(|e| BadInput(format!("{}: {e}", args.file.display())))?;
    let header = &recording.header;
    let map_path = match &args.map {
        Some(p) => Some(p.clone()),
        None => {
            // The name comes from a file: never let it point outside `maps/`.
            let plain = !header.map.is_empty()
                && header
                    .map
                    .chars()
                    .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | ' ' | '.'))
                && !header.map.contains("..");
            if !plain {
                return Err(BadInput(format!(
                    "the recording names its map {:?}, which is not a plain name; pass the map with --map",
                    header.map
                ))
                .into());
            }
            let guess = Path::new("maps").join(format!("{}.geojson", header.map));
            if guess.exists() {
                Some(guess)
            } else if header.map == "hospital" {
                None
            } else {
                return Err(BadInput(format!(
                    "the recording was made on map {:?}; pass it with --map",
                    header.map
                ))
                .into());
            }
        }
    };
    let loaded = load_map(map_path.as_deref())?;
    let plan = Arc::new(loaded.plan);
    let tree = match &args.tree {
        Some(path) => load_tree_file(path).map_err(|e| BadInput(e.to_string()))?,
        None => {
            // A recording is input like any other: its tree is checked as `--tree` is.
            signnav::bt::validate_tree(&header.tree).map_err(|problems| {
                BadInput(format!(
                    "{}: the recorded tree is invalid: {}",
                    args.file.display(),
                    problems.join("; ")
                ))
            })?;
            header.tree.clone()
        }
    };
    let start = plan.node_index(header.start_node_id).ok_or_else(|| {
        BadInput(format!(
            "start node id {} of the recording is not in {}",
            header.start_node_id, loaded.label
        ))
    })?;
    let mut config = MissionConfig::new(&header.goal, start);
    config.keep_belief_snapshots = args.outputs.render_belief.is_some();
    config.start_known = header.start_known;
    config.seed = header.seed;
    config.strategy = header.strategy;
    config.perception = header.perception.clone();
    config.max_time_s = header.max_time_s;
    config.dt_s = header.dt_s;
    config.success_radius_m = header.success_radius_m;
    config.start_yaw_deg = header.start_yaw_deg;
    if let Some(camera) = header.camera {
        config.intrinsics = camera;
    }
    if let Some(servo) = header.servo {
        config.servo = servo;
    }
    if let Some(p) = header.skip_boards_when_sure {
        config.skip_boards_when_sure = p;
    }
    if let Some(line) = recording.cut_short_line {
        eprintln!(
            "warning: {}: line {line}, the last, was cut short (the recording was killed while \
             writing it) and is left out",
            args.file.display()
        );
    }
    // Past its last call the recording has nothing to say: the replay stops there.
    let world = ReplayWorld::new(recording.calls.clone()).stop_at_end(Arc::clone(&stop));
    let mut mission =
        Mission::new(Arc::clone(&plan), world, config).map_err(|e| BadInput(e.to_string()))?;
    if !quiet {
        mission.on_event(print_progress);
    }
    let stream_errors = StreamErrors::default();
    stream_outputs(&mut mission, None, args.tick_log.as_deref(), &stream_errors)?;
    let mcap = open_mcap(&args.outputs, &plan, header, &tree)?;
    stream_mcap(&mut mission, mcap.as_ref(), &stream_errors);
    mission.stop_when(stop);
    let (outcome, world) = mission.run_returning_world(&tree);
    close_mcap(
        mcap,
        &outcome,
        args.outputs.mcap.as_deref(),
        &stream_errors,
        quiet,
    );
    if world.ran_past_the_end() {
        let last_s = recording
            .calls
            .last()
            .map_or(0.0, |c| c.tick as f64 * header.dt_s);
        eprintln!(
            "replay: the recording ends at t = {last_s:.1} s (call {} of {}): the run was \
             interrupted there, and the replay stopped with it",
            recording.calls.len(),
            recording.calls.len()
        );
    }
    if !quiet {
        match world.divergences.first() {
            None => eprintln!(
                "replay: every request matched the recording ({} calls)",
                recording.calls.len()
            ),
            Some(d) => eprintln!(
                "replay: diverged from the recording at call {} (tick {}, {:.1} s): the recording \
                 asked \"{}\", this replay asked \"{}\"; {} divergences in all",
                d.call_index,
                d.recorded_tick,
                d.recorded_tick as f64 * header.dt_s,
                d.expected.describe(),
                d.asked.describe(),
                world.divergences.len()
            ),
        }
    }
    let diverged = !world.divergences.is_empty();
    if diverged && args.tree.is_some() {
        // Said even with -q: the success line below would otherwise read as the new tree's.
        eprintln!(
            "replay: with --tree, the world's answers still come from the recording: from \
             the first divergence on, the tree was answered for requests the recorded run \
             made, so the outcome below is not what this tree would do (run `signnav mission \
             --tree` for that)"
        );
    }
    let outcome = finish(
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
    .context("writing replay outputs")?;
    // A replay that did not follow its recording did not reproduce the run.
    Ok(if diverged { Outcome::Failed } else { outcome })
}
