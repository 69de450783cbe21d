//! `bench --generated N`: mixed generated buildings drawn from a seed range, a row per
//! size class, per sign-density class and overall, then the failures by class with one
//! episode of each to rerun (the buildings are made in memory, so a rerun hint starts
//! with the `map generate` that makes its building).

use super::*;

/// The size classes the generated benchmark reports by (junctions asked for).
fn size_class(junctions: usize) -> &'static str {
    match junctions {
        0..=40 => "gen 10-40 j",
        41..=300 => "gen 41-300 j",
        _ => "gen 301-2000 j",
    }
}

/// The sign-density classes it reports by (share of junctions with a board).
fn density_class(sign_density: f64) -> &'static str {
    if sign_density < 0.4 {
        "gen boards 1/3"
    } else if sign_density < 0.6 {
        "gen boards 1/2"
    } else if sign_density < 0.9 {
        "gen boards 3/4"
    } else {
        "gen boards all"
    }
}

/// Row labels of the generated benchmark, in print order: by size, by density, overall.
const GENERATED_ROWS: [&str; 8] = [
    "gen 10-40 j",
    "gen 41-300 j",
    "gen 301-2000 j",
    "gen boards 1/3",
    "gen boards 1/2",
    "gen boards 3/4",
    "gen boards all",
    "generated",
];

/// One generated episode's outcome, with what reruns it.
#[derive(serde::Serialize)]
struct GeneratedRun {
    building_seed: u64,
    junctions: usize,
    size: &'static str,
    sign_density: f64,
    density: &'static str,
    strategy: String,
    sensors: String,
    report: MissionReport,
    cost: EpisodeCost,
    failure: Option<signnav::bench::FailureClass>,
}

/// `bench --generated N`: mixed generated buildings, a row per size class and overall,
/// then failures by class with one episode of each to rerun.
pub(super) fn run_generated(
    args: &BenchArgs,
    count: usize,
    quiet: bool,
    stop: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<Outcome> {
    signnav::limits::count("--generated", count, 1, MAX_GENERATED)
        .map_err(|e| BadInput(e.to_string()))?;
    signnav::limits::count("--per-building", args.per_building, 1, 1_000)
        .map_err(|e| BadInput(e.to_string()))?;
    if !(args.max_time_s.is_finite() && args.max_time_s > 0.0) {
        return Err(BadInput("--max-time-s must be a positive number of seconds".into()).into());
    }
    let (tree, strategies, sensor_choices) = choices(args)?;
    let arms = arms(&strategies, !args.no_boards_worth, !args.no_sign_bound);
    let faults = args.faults.faults()?;
    let started = Instant::now();
    let progress = (!quiet).then(|| {
        let bar = indicatif::ProgressBar::new(count as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} buildings {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let mut runs: Vec<GeneratedRun> = Vec::new();
    for i in 0..count {
        let building_seed = args.seed.wrapping_add(i as u64);
        let options = signnav::floorplan::generate::GenerateOptions::mixed(building_seed);
        let json = signnav::floorplan::generate::generate(&options)
            .with_context(|| format!("generating building {building_seed}"))?;
        let signed = Arc::new(
            plan_with_faults(json, "generated", &faults, building_seed)
                .with_context(|| format!("loading generated building {building_seed}"))?,
        );
        let bare = worth::bare_if_needed(&arms, &signed);
        let episodes = sample_episodes(&signed, args.per_building, building_seed);
        for (&arm, &sensors) in arms
            .iter()
            .flat_map(|s| sensor_choices.iter().map(move |x| (s, x)))
            .filter(|(a, x)| a.runs_with(**x, sensor_choices[0]))
        {
            let sensors = arm.sensors(sensors);
            let perception = arm.perception(args.perception.name());
            let strategy = arm.strategy;
            let plan = arm.plan(&signed, &bare);
            let episode_runs = run_episodes_until(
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
                &|| {},
                stop,
            )
            .map_err(|e| BadInput(e.to_string()))?;
            for run in episode_runs {
                runs.push(GeneratedRun {
                    building_seed,
                    junctions: options.junctions,
                    size: size_class(options.junctions),
                    sign_density: options.sign_density,
                    density: density_class(options.sign_density),
                    strategy: arm.name().to_string(),
                    sensors: sensors.name().to_string(),
                    failure: run.failure,
                    report: run.report,
                    cost: run.cost,
                });
            }
        }
        if let Some(bar) = &progress {
            bar.set_message(format!("({} junctions)", options.junctions));
            bar.inc(1);
        }
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
    }
    if let Some(bar) = &progress {
        bar.finish_and_clear();
    }
    let wall_s = started.elapsed().as_secs_f64();
    print_header()?;
    let mut summaries = Vec::new();
    for &arm in &arms {
        for &sensors in &sensor_choices {
            if !arm.runs_with(sensors, sensor_choices[0]) {
                continue;
            }
            let sensors = arm.sensors(sensors);
            for row in GENERATED_ROWS {
                let members: Vec<&GeneratedRun> = runs
                    .iter()
                    .filter(|r| r.strategy == arm.name() && r.sensors == sensors.name())
                    .filter(|r| row == "generated" || r.size == row || r.density == row)
                    .collect();
                if members.is_empty() {
                    continue;
                }
                let reports: Vec<MissionReport> =
                    members.iter().map(|r| r.report.clone()).collect();
                let costs: Vec<EpisodeCost> = members.iter().map(|r| r.cost).collect();
                let mut s = with_costs(
                    summarize(
                        row,
                        arm.strategy,
                        arm.perception(args.perception.name()),
                        sensors,
                        &reports,
                    ),
                    &costs,
                );
                s.strategy = arm.name().to_string();
                print_row(&s, (row == "generated").then_some(wall_s))?;
                summaries.push(s);
            }
        }
    }
    let worth = boards_worth(&summaries);
    worth::print_boards_worth(&worth)?;
    outln!()?;
    outln!("failures by class (strategy, sensors: class count, one episode to rerun):")?;
    for &arm in &arms {
        let strategy = arm.strategy;
        for &sensors in &sensor_choices {
            if !arm.runs_with(sensors, sensor_choices[0]) {
                continue;
            }
            let sensors = arm.sensors(sensors);
            let mut by_class: std::collections::BTreeMap<
                signnav::bench::FailureClass,
                Vec<&GeneratedRun>,
            > = Default::default();
            for r in runs
                .iter()
                .filter(|r| r.strategy == arm.name() && r.sensors == sensors.name())
            {
                if let Some(class) = r.failure {
                    by_class.entry(class).or_default().push(r);
                }
            }
            if by_class.is_empty() {
                outln!("  {} {}: none", arm.name(), sensors.name())?;
            }
            for (class, list) in by_class {
                let r = list[0];
                let faults = arm_faults(&faults, arm.boards);
                let rerun = Rerun {
                    tree: args.tree.as_deref(),
                    max_time_s: args.max_time_s,
                    plates: args.plates,
                    faults: &faults,
                    faults_seed: r.building_seed,
                };
                let (map_step, map_flag) = rerun.map_step(Some("b.geojson"));
                outln!(
                    "  {} {}: {} x{}: signnav map generate --mixed --seed {} --out b.geojson && {}signnav mission{} --goal {:?} --start {} --seed {} --strategy {} --sensors {} --perception {}{}",
                    arm.name(),
                    sensors.name(),
                    class.name(),
                    list.len(),
                    r.building_seed,
                    map_step,
                    map_flag,
                    r.report.goal,
                    r.report.start_node,
                    r.report.seed,
                    strategy.name(),
                    sensors.name(),
                    arm.perception(args.perception.name()),
                    rerun.mission_flags(r.report.shortest_path_m),
                )?;
            }
        }
    }
    #[cfg(feature = "plots")]
    if let Some(plot) = &args.plot {
        signnav::render::bench_plot::plot_generated(&summaries, plot)
            .map_err(|e| anyhow::anyhow!("plotting {}: {e}", plot.display()))?;
    }
    if let Some(out) = &args.out {
        write_output(
            out,
            &serde_json::to_string(
                &serde_json::json!({"summaries": summaries, "boards_worth": worth, "runs": runs}),
            )?,
        )?;
    }
    Ok(stopped_or_done(stop, runs.len()))
}
