//! `signnav bench`: navigation benchmark over maps and strategies.

use super::{write_output, BadInput, Outcome};
use crate::bench::{run_episodes, sample_episodes, summarize, BenchSummary};
use crate::bt::{default_tree, load_tree_file};
use crate::floorplan::FloorPlan;
use crate::mission::Strategy;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// A floor plan file or a folder of `*.geojson` files.
    #[arg(long, default_value = "maps")]
    pub maps: PathBuf,
    #[arg(long, default_value_t = 50)]
    pub episodes: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Strategies to compare (repeat the flag); default: signs, explore and oracle.
    #[arg(long, value_enum)]
    pub strategy: Vec<Strategy>,
    #[arg(long, default_value = "noisy")]
    pub perception: String,
    /// Simulated sensors (repeat to compare): `noisy` (the default: drifting odometry,
    /// noisy openings, missed and misread plates, tracker id switches), `laser` (as noisy,
    /// with the openings read from a laser scan of the plan's corridors) or `ideal`.
    #[arg(long, value_enum)]
    pub sensors: Vec<crate::sim::Sensors>,
    #[arg(long, default_value_t = 900.0)]
    pub max_time_s: f64,
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// Write all summaries and per-episode reports as JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw mean SPL per strategy and map (.svg or .png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Instead of missions, time belief updates on each map and on synthetic grids of
    /// these sizes (e.g. `--belief-timing 1000,10000`).
    #[arg(long, value_delimiter = ',')]
    pub belief_timing: Option<Vec<usize>>,
}

pub fn run(args: BenchArgs, quiet: bool) -> anyhow::Result<Outcome> {
    crate::limits::count(
        "--episodes",
        args.episodes,
        1,
        crate::limits::MAX_BENCH_EPISODES,
    )
    .map_err(|e| BadInput(e.to_string()))?;
    if !(args.max_time_s.is_finite() && args.max_time_s > 0.0) {
        return Err(BadInput(format!(
            "--max-time-s must be a positive number of seconds, got {}",
            args.max_time_s
        ))
        .into());
    }
    let files: Vec<PathBuf> = if args.maps.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&args.maps)
            .with_context(|| format!("reading {}", args.maps.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "geojson"))
            .collect();
        v.sort();
        v
    } else {
        vec![args.maps.clone()]
    };
    if files.is_empty() {
        return Err(BadInput(format!(
            "no *.geojson floor plans in {}",
            args.maps.display()
        ))
        .into());
    }
    if let Some(sizes) = &args.belief_timing {
        println!(
            "{:<22} {:>11} {:>10} {:>10} {:>11} {:>10} {:>9}",
            "map", "route nodes", "hypotheses", "motion ms", "openings ms", "sign ms", "sign p90"
        );
        let mut plans = Vec::new();
        for file in &files {
            plans.push(Arc::new(
                FloorPlan::load(file).map_err(|e| BadInput(e.to_string()))?,
            ));
        }
        for &n in sizes {
            plans.push(Arc::new(
                crate::bench::synthetic_grid_plan(n).map_err(BadInput)?,
            ));
        }
        for plan in &plans {
            let t = crate::bench::time_belief_updates(plan, 20);
            println!(
                "{:<22} {:>11} {:>10} {:>10.3} {:>11.3} {:>10.3} {:>9.3}",
                t.map,
                t.route_nodes,
                t.hypotheses,
                t.motion_ms_median,
                t.openings_ms_median,
                t.sign_ms_median,
                t.sign_ms_p90
            );
        }
        return Ok(Outcome::Success);
    }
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
    let sensor_choices = if args.sensors.is_empty() {
        vec![crate::sim::Sensors::Noisy]
    } else {
        args.sensors.clone()
    };
    let mut summaries: Vec<BenchSummary> = Vec::new();
    let mut all = Vec::new();
    println!(
        "{:<18} {:<8} {:<7} {:>8} {:>8} {:>6} {:>10} {:>6} {:>9} {:>7} {:>9} {:>7} {:>7}",
        "map",
        "strategy",
        "sensors",
        "episodes",
        "success",
        "SPL",
        "path/short",
        "signs",
        "loc.after",
        "wrong",
        "ok<=2sig",
        "timecap",
        "wall s"
    );
    for file in &files {
        let plan = Arc::new(FloorPlan::load(file).map_err(|e| BadInput(e.to_string()))?);
        let episodes = sample_episodes(&plan, args.episodes, args.seed);
        for (&strategy, &sensors) in strategies
            .iter()
            .flat_map(|s| sensor_choices.iter().map(move |x| (s, x)))
        {
            let started = Instant::now();
            let reports = run_episodes(
                &plan,
                &tree,
                &episodes,
                strategy,
                &args.perception,
                sensors,
                args.max_time_s,
            )
            .map_err(BadInput)?;
            let wall = started.elapsed().as_secs_f64();
            let s = summarize(&plan.name, strategy, &args.perception, sensors, &reports);
            let opt = |v: Option<f64>, digits: usize| {
                v.map_or("-".to_string(), |x| format!("{x:.digits$}"))
            };
            println!(
                "{:<18} {:<8} {:<7} {:>8} {:>8.3} {:>6.3} {:>10.3} {:>6.2} {:>9} {:>7.3} {:>9} {:>7.3} {:>7.2}",
                s.map,
                s.strategy,
                s.sensors,
                s.episodes,
                s.success_rate,
                s.mean_spl,
                s.mean_path_over_shortest,
                s.mean_signs_read,
                opt(s.localized_after_signs_median, 1),
                s.wrong_localization_rate,
                opt(s.correct_after_two_signs_rate, 3),
                s.time_capped_rate,
                wall
            );
            if !quiet {
                for r in reports.iter().filter(|r| !r.success).take(3) {
                    eprintln!(
                        "  failed: goal {:?} from node {} seed {}: {}",
                        r.goal, r.start_node, r.seed, r.stop_reason
                    );
                }
            }
            all.push(serde_json::json!({"summary": s, "episodes": reports}));
            summaries.push(s);
        }
    }
    if let Some(plot) = &args.plot {
        crate::bench::plot_spl(&summaries, plot)
            .map_err(|e| anyhow::anyhow!("plotting {}: {e}", plot.display()))?;
    }
    if let Some(out) = &args.out {
        write_output(
            out,
            &serde_json::to_string_pretty(
                &serde_json::json!({"summaries": summaries, "runs": all}),
            )?,
        )?;
    }
    Ok(Outcome::Success)
}
