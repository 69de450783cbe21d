//! `signnav bench`: navigation benchmark over maps and strategies.
//!
//! Its flags, and the maps mode; generated buildings are `generated`, the maps `maps`, the
//! table `table`, the boards' worth arms `worth`, the episode logic the library's `bench`.

use crate::cli::stdout::outln;

use super::{write_output, BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::bench::{
    run_episodes_until, sample_episodes, summarize, with_costs, BenchSummary, EpisodeCost,
    EpisodeSetup,
};
use signnav::bt::default_tree;
use signnav::floorplan::FloorPlan;
use signnav::mission::report::MissionReport;
use signnav::mission::Strategy;
use signnav::tree_xml::load_tree as load_tree_file;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use worth::{arms, boards_worth};

mod generated;
mod maps;
mod table;
mod worth;

pub(crate) use table::COLUMNS;
use table::{print_header, print_row};

/// Simulated perception in a benchmark: a parser on its own, or `rendered+PARSER` (camera
/// frames rendered and the real chain run on them, the crops read by PARSER).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchPerception {
    Oracle,
    Recorded,
    Noisy,
    NoisyUncalibrated,
    Offline,
    #[value(name = "rendered+offline")]
    RenderedOffline,
    #[value(name = "rendered+oracle")]
    RenderedOracle,
    #[value(name = "rendered+recorded")]
    RenderedRecorded,
    #[value(name = "rendered+noisy")]
    RenderedNoisy,
}

impl BenchPerception {
    /// The name on the command line, in the summaries and in the reports' `perception`.
    pub fn name(self) -> &'static str {
        match self {
            BenchPerception::Oracle => "oracle",
            BenchPerception::Recorded => "recorded",
            BenchPerception::Noisy => "noisy",
            BenchPerception::NoisyUncalibrated => "noisy-uncalibrated",
            BenchPerception::Offline => "offline",
            BenchPerception::RenderedOffline => "rendered+offline",
            BenchPerception::RenderedOracle => "rendered+oracle",
            BenchPerception::RenderedRecorded => "rendered+recorded",
            BenchPerception::RenderedNoisy => "rendered+noisy",
        }
    }
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// A floor plan file or a folder of `*.geojson` files [default: ./maps where it is a
    /// folder (a checkout), else the embedded hospital].
    #[arg(long)]
    pub maps: Option<PathBuf>,
    /// Random start/goal episodes per map, strategy and sensor model (1 to 100,000).
    #[arg(long, default_value_t = 50)]
    pub episodes: usize,
    /// Seed of the episodes' starts, goals and noise: the same seed gives the same table.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Strategies to compare (repeat the flag); default: signs, mapless, explore and oracle.
    #[arg(long, value_enum)]
    pub strategy: Vec<Strategy>,
    /// Simulated perception: oracle, recorded, noisy (default), noisy-uncalibrated, offline
    /// (the offline reader on each board drawn as the camera would crop it), or
    /// rendered+PARSER (camera frames rendered, the real chain run on them, crops read by
    /// PARSER: offline, oracle, recorded, noisy). offline needs the OCR models.
    #[arg(long, value_enum, default_value_t = BenchPerception::Noisy)]
    pub perception: BenchPerception,
    /// Simulated sensors (repeat to compare): `noisy` (the default: drifting odometry,
    /// noisy openings, missed and misread plates, tracker id switches), `laser` (as noisy,
    /// with the openings read from a laser scan of the plan's corridors) or `ideal`.
    #[arg(long, value_enum)]
    pub sensors: Vec<signnav::sim::Sensors>,
    /// Simulated time limit per episode, seconds.
    #[arg(long, default_value_t = 900.0, value_parser = crate::cli::shared_args::positive_seconds)]
    pub max_time_s: f64,
    /// Behaviour tree (JSON) every episode runs; default: trees/default.json (embedded).
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Write all summaries and per-episode reports as JSON (with `--belief-timing`, the
    /// timings).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw mean SPL per strategy and map (.svg or .png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Instead of missions, time belief updates on each map and on synthetic grids of
    /// these sizes (e.g. `--belief-timing 1000,10000`).
    #[arg(long, value_delimiter = ',')]
    pub belief_timing: Option<Vec<usize>>,
    /// Instead of `--maps`, this many buildings from `map generate --mixed` with seeds
    /// `--seed`, `--seed`+1, ...: sizes, levels, layouts and features mixed. The table
    /// then has a row per building size and overall, and the failures by class.
    #[arg(long)]
    pub generated: Option<usize>,
    /// Episodes per generated building (`--generated`).
    #[arg(long, default_value_t = 3)]
    pub per_building: usize,
    /// `signs` reads every board it meets, also once it is sure where it is (by default
    /// it passes boards by when its belief holds one pose with probability >= 0.8).
    #[arg(long)]
    pub read_every_board: bool,
    /// Signage faults applied to every map first (`map perturb`, seeded by `--seed`).
    #[command(flatten)]
    pub faults: super::map::SignageFaultArgs,
    /// A robot fault in every episode, striking 30% of the way in (`sim::faults`).
    #[arg(long, value_enum)]
    pub fault: Option<signnav::sim::faults::RobotFaultKind>,
    /// Share of corridors a junction does not show (`noisy` sensors; default 0.03).
    #[arg(long, value_parser = super::shared_args::share)]
    pub opening_miss: Option<f64>,
    /// Chance that a junction shows a corridor that is not there (`noisy` sensors;
    /// default 0.03).
    #[arg(long, value_parser = super::shared_args::share)]
    pub opening_spurious: Option<f64>,
    /// Which doors carry plates: `rooms` (the default: rooms' doors, some plates missing,
    /// stale or foreign; no plate for a wing, an area, an entrance or a lift), `all`
    /// (every place, none missing) or `off`.
    #[arg(long, value_enum, default_value_t = signnav::sim::plates::PlateModel::Rooms)]
    pub plates: signnav::sim::plates::PlateModel,
    /// Leave out the `no-boards` row (`signs` on the same episodes with every board
    /// taken down) and the boards' worth it gives.
    #[arg(long)]
    pub no_boards_worth: bool,

    /// Leave out the `sign-bound` row (`mapless` with perfect reading and ideal sensors,
    /// on the same episodes: how well the building is signed, so a `mapless` miss can be
    /// laid at the signage's door or at the robot's).
    #[arg(long)]
    pub no_sign_bound: bool,
}

impl BenchArgs {
    fn opening_errors(&self) -> signnav::bench::OpeningErrorRates {
        signnav::bench::OpeningErrorRates {
            miss: self.opening_miss,
            spurious: self.opening_spurious,
        }
    }
}

/// A floor plan from its GeoJSON with the run's signage faults applied (none: as it is).
fn plan_with_faults(
    json: serde_json::Value,
    name: &str,
    faults: &signnav::floorplan::perturb::SignageFaults,
    seed: u64,
) -> anyhow::Result<FloorPlan> {
    let json = if faults.is_none() {
        json
    } else {
        signnav::floorplan::perturb::perturb_geojson(&json, faults, seed).0
    };
    signnav::floorplan::parse_floor_plan(&json.to_string(), name)
        .map_err(|e| BadInput(format!("{name}: {e}")).into())
}

/// Generated buildings at most per run.
const MAX_GENERATED: usize = 10_000;

pub fn run(args: BenchArgs, quiet: bool) -> anyhow::Result<Outcome> {
    // Claimed first: a signal stops the bench after the episodes under way, which it keeps.
    let stop = super::signals::stop_flag();
    #[cfg(feature = "onnx")]
    {
        let name = args.perception.name();
        if name.starts_with("rendered") || name == "offline" {
            super::require_ocr_models()?;
        }
    }
    super::run_files::RunFiles::new()
        .input("--tree", args.tree.as_deref())
        .output("--out", args.out.as_deref())
        .output("--plot", args.plot.as_deref())
        .check()?;
    signnav::limits::count(
        "--episodes",
        args.episodes,
        1,
        signnav::limits::MAX_BENCH_EPISODES,
    )
    .map_err(|e| BadInput(e.to_string()))?;
    if !(args.max_time_s.is_finite() && args.max_time_s > 0.0) {
        return Err(BadInput(format!(
            "--max-time-s must be a positive number of seconds, got {}",
            args.max_time_s
        ))
        .into());
    }
    let files = maps::bench_maps(args.maps.as_deref())?;
    if matches!(files[..], [maps::BenchMap::Embedded]) && !quiet {
        eprintln!(
            "no --maps and no ./maps folder: benchmarking the embedded hospital (--maps FILE or \
             FOLDER for others)"
        );
    }
    if let Some(count) = args.generated {
        return generated::run_generated(&args, count, quiet, &stop);
    }
    if let Some(sizes) = &args.belief_timing {
        outln!(
            "{:<22} {:>11} {:>10} {:>10} {:>10} {:>11} {:>12} {:>10} {:>9}",
            "map",
            "route nodes",
            "hypotheses",
            "motion ms",
            "motion p90",
            "openings ms",
            "openings p90",
            "sign ms",
            "sign p90"
        )?;
        let mut plans = Vec::new();
        for file in &files {
            plans.push(Arc::new(file.load(&Default::default(), args.seed)?));
        }
        for &n in sizes {
            plans.push(Arc::new(
                signnav::bench::synthetic_grid_plan(n).map_err(|e| BadInput(e.to_string()))?,
            ));
        }
        let mut timings = Vec::with_capacity(plans.len());
        for plan in &plans {
            let t = signnav::bench::time_belief_updates(plan, 20);
            outln!(
                "{:<22} {:>11} {:>10} {:>10.3} {:>10.3} {:>11.3} {:>12.3} {:>10.3} {:>9.3}",
                t.map,
                t.route_nodes,
                t.hypotheses,
                t.motion_ms_median,
                t.motion_ms_p90,
                t.openings_ms_median,
                t.openings_ms_p90,
                t.sign_ms_median,
                t.sign_ms_p90
            )?;
            timings.push(t);
        }
        if let Some(path) = &args.out {
            super::write_output(path, &serde_json::to_string_pretty(&timings)?)?;
        }
        return Ok(Outcome::Success);
    }
    let (tree, strategies, sensor_choices) = choices(&args)?;
    let faults = args.faults.faults()?;
    if !faults.is_none() && !quiet {
        eprintln!("signage faults on every map: {}", faults.label());
    }
    let mut summaries: Vec<BenchSummary> = Vec::new();
    let mut all = Vec::new();
    print_header()?;
    let arms = arms(&strategies, !args.no_boards_worth, !args.no_sign_bound);
    let runs = files.len() * arms.len() * sensor_choices.len();
    let mut run_index = 0;
    'maps: for file in &files {
        let signed = Arc::new(file.load(&faults, args.seed)?);
        let bare = worth::bare_if_needed(&arms, &signed);
        let episodes = sample_episodes(&signed, args.episodes, args.seed);
        if episodes.is_empty() {
            // A row of 0 episodes would print NaN and exit 0.
            return Err(BadInput(format!(
                "{}: no episode can be drawn on it: no named place has a route node that \
                 another node reaches (see `signnav map check {}`)",
                file.label(),
                file.label()
            ))
            .into());
        }
        if episodes.len() < args.episodes && !quiet {
            eprintln!(
                "{}: only {} of the {} episodes asked for could be drawn",
                file.label(),
                episodes.len(),
                args.episodes
            );
        }
        for (&arm, &sensors) in arms
            .iter()
            .flat_map(|s| sensor_choices.iter().map(move |x| (s, x)))
            .filter(|(a, x)| a.runs_with(**x, sensor_choices[0]))
        {
            let sensors = arm.sensors(sensors);
            let perception = arm.perception(args.perception.name());
            let strategy = arm.strategy;
            let plan = arm.plan(&signed, &bare);
            run_index += 1;
            let label = format!(
                "{} / {} / {} sensors",
                plan.name,
                arm.name(),
                sensors.name()
            );
            // A bar on a terminal; indicatif draws nothing when stderr is not one.
            let bar = (!quiet).then(|| {
                let bar = indicatif::ProgressBar::new(episodes.len() as u64);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{prefix} [{bar:30}] {pos}/{len} episodes {elapsed}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar.set_prefix(format!("[{run_index}/{runs}] {label}"));
                bar
            });
            let started = Instant::now();
            let runs = run_episodes_until(
                plan,
                &tree,
                &EpisodeSetup {
                    episodes: &episodes,
                    strategy,
                    perception,
                    sensors,
                    max_time_s: args.max_time_s,
                    fault: args.fault,
                    read_every_board: args.read_every_board,
                    opening_errors: args.opening_errors(),
                    plates: args.plates,
                },
                &|| {
                    if let Some(bar) = &bar {
                        bar.inc(1);
                    }
                },
                &stop,
            )
            .map_err(|e| BadInput(e.to_string()))?;
            if let Some(bar) = bar {
                bar.finish_and_clear();
            }
            if runs.is_empty() {
                break 'maps;
            }
            let wall = started.elapsed().as_secs_f64();
            let costs: Vec<EpisodeCost> = runs.iter().map(|r| r.cost).collect();
            let reports: Vec<MissionReport> = runs.into_iter().map(|r| r.report).collect();
            let mut s = with_costs(
                summarize(&plan.name, strategy, perception, sensors, &reports),
                &costs,
            );
            s.strategy = arm.name().to_string();
            print_row(&s, Some(wall))?;
            if !quiet {
                report_failures(
                    file,
                    &label,
                    &reports,
                    strategy,
                    sensors,
                    perception,
                    args.fault,
                    &Rerun {
                        tree: args.tree.as_deref(),
                        max_time_s: args.max_time_s,
                        plates: args.plates,
                        faults: &arm_faults(&faults, arm.boards),
                        faults_seed: args.seed,
                    },
                );
            }
            all.push(serde_json::json!({"summary": s, "episodes": reports}));
            summaries.push(s);
            if stop.load(std::sync::atomic::Ordering::SeqCst) {
                break 'maps;
            }
        }
    }
    let worth = boards_worth(&summaries);
    worth::print_boards_worth(&worth)?;
    #[cfg(feature = "plots")]
    if let Some(plot) = &args.plot {
        signnav::render::bench_plot::plot_bench(&summaries, plot)
            .map_err(|e| anyhow::anyhow!("plotting {}: {e}", plot.display()))?;
    }
    if let Some(out) = &args.out {
        write_output(
            out,
            &serde_json::to_string_pretty(
                &serde_json::json!({"summaries": summaries, "boards_worth": worth, "runs": all}),
            )?,
        )?;
    }
    Ok(stopped_or_done(
        &stop,
        summaries.iter().map(|s| s.episodes).sum(),
    ))
}

type Choices = (
    signnav::bt::Behavior<signnav::bt::Action>,
    Vec<Strategy>,
    Vec<signnav::sim::Sensors>,
);

/// The tree, strategies and sensor models a bench run compares.
fn choices(args: &BenchArgs) -> anyhow::Result<Choices> {
    let tree = match &args.tree {
        Some(p) => load_tree_file(p).map_err(|e| BadInput(e.to_string()))?,
        None => default_tree(),
    };
    let strategies = if args.strategy.is_empty() {
        vec![
            Strategy::Signs,
            Strategy::Mapless,
            Strategy::Explore,
            Strategy::Oracle,
        ]
    } else {
        args.strategy.clone()
    };
    let sensors = if args.sensors.is_empty() {
        vec![signnav::sim::Sensors::Noisy]
    } else {
        args.sensors.clone()
    };
    Ok((tree, strategies, sensors))
}

/// What a rerun of one episode needs besides its goal, start and seed: everything the
/// bench set that a mission would not do by default.
struct Rerun<'a> {
    tree: Option<&'a std::path::Path>,
    /// The bench's `--max-time-s` (an episode gets at least 5 times its shortest way).
    max_time_s: f64,
    plates: signnav::sim::plates::PlateModel,
    faults: &'a signnav::floorplan::perturb::SignageFaults,
    /// The seed the signage faults were drawn with.
    faults_seed: u64,
}

impl Rerun<'_> {
    /// The mission flags (" --tree T --plates all"; empty when all are defaults) for an
    /// episode whose shortest way is `shortest_m`.
    fn mission_flags(&self, shortest_m: f64) -> String {
        let mut flags = String::new();
        let max_time_s = signnav::bench::episode_time_limit_s(self.max_time_s, shortest_m);
        if max_time_s != signnav::mission::MissionConfig::DEFAULT_MAX_TIME_S {
            flags.push_str(&format!(" --max-time-s {max_time_s}"));
        }
        if let Some(tree) = self.tree {
            flags.push_str(&format!(" --tree {}", tree.display()));
        }
        if self.plates != signnav::sim::plates::PlateModel::Rooms {
            flags.push_str(&format!(" --plates {}", self.plates.name()));
        }
        flags
    }

    /// `map` as the rerun's map: the bench's signage faults applied first, when any.
    /// The step that makes the episode's map (the faults applied, if any) and the
    /// `--map` flag of the mission (none for the embedded hospital without faults: the
    /// mission's own default).
    fn map_step(&self, map: Option<&str>) -> (String, String) {
        if self.faults.is_none() {
            return (
                String::new(),
                map.map_or(String::new(), |m| format!(" --map {m}")),
            );
        }
        // The embedded hospital is the checkout's maps/hospital.geojson.
        let map = map.unwrap_or("maps/hospital.geojson");
        (
            format!(
                "signnav map perturb {map} --out perturbed.geojson --seed {}{} && ",
                self.faults_seed,
                self.faults.flags()
            ),
            " --map perturbed.geojson".to_string(),
        )
    }
}

/// How a bench ends: a stop by a signal says so (exit 1, the table and `--out` hold the
/// `episodes` finished), else success.
fn stopped_or_done(stop: &std::sync::atomic::AtomicBool, episodes: usize) -> Outcome {
    if stop.load(std::sync::atomic::Ordering::SeqCst) {
        eprintln!(
            "stopped by a signal: the table (and --out) hold the {episodes} episodes finished"
        );
        Outcome::Failed
    } else {
        Outcome::Success
    }
}

/// The signage faults an arm's episodes met: the no-boards arm takes every board down
/// after the bench's own faults.
fn arm_faults(
    faults: &signnav::floorplan::perturb::SignageFaults,
    boards: bool,
) -> signnav::floorplan::perturb::SignageFaults {
    let mut faults = faults.clone();
    if !boards {
        faults.remove_signs = 1.0;
    }
    faults
}

/// The first failures of a run, each with the command that reruns it, and how many more.
#[allow(clippy::too_many_arguments)] // each is one thing the rerun needs
fn report_failures(
    map: &maps::BenchMap,
    label: &str,
    reports: &[signnav::mission::report::MissionReport],
    strategy: Strategy,
    sensors: signnav::sim::Sensors,
    perception: &str,
    fault: Option<signnav::sim::faults::RobotFaultKind>,
    rerun: &Rerun<'_>,
) {
    let (map_step, map_flag) = rerun.map_step(map.rerun_path().as_deref());
    const SHOWN: usize = 3;
    let failed: Vec<_> = reports.iter().filter(|r| !r.success).collect();
    for r in failed.iter().take(SHOWN) {
        let extra = rerun.mission_flags(r.shortest_path_m);
        let fault = fault.map_or(String::new(), |f| {
            format!(
                " --fault {} --fault-at-s {}",
                f.name(),
                signnav::bench::fault_time_s(
                    r.shortest_path_m,
                    signnav::sim::SimConfig::default().speed_mps
                )
            )
        });
        eprintln!(
            "  failed ({label}): goal {:?} from node {} seed {}: {}; rerun: {map_step}signnav mission\
             {map_flag} --goal {:?} --start {} --seed {} --strategy {} --sensors {} --perception {}{fault}{extra}",
            r.goal,
            r.start_node,
            r.seed,
            r.stop_reason,
            r.goal,
            r.start_node,
            r.seed,
            strategy.name(),
            sensors.name(),
            perception
        );
    }
    if failed.len() > SHOWN {
        eprintln!("  ... and {} more failed ({label})", failed.len() - SHOWN);
    }
}
