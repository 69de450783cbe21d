//! Navigation benchmark: many missions with random starts and goals, in parallel, with
//! success rate and SPL per map and strategy.

use crate::bt::{Action, Behavior};
use crate::floorplan::FloorPlan;
use crate::mission::report::MissionReport;
use crate::mission::{default_heading_rad, Mission, MissionConfig, Strategy};
use crate::sim::perception_models::perception_by_name;
use crate::sim::{Sensors, SimConfig, SimWorld};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;

mod belief_timing;
pub use belief_timing::{synthetic_grid_plan, time_belief_updates, BeliefTiming};

/// Why a batch of episodes could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(
        "{perception}: the rendered camera's detector and OCR need the `onnx` feature, \
         which this signnav was built without"
    )]
    RenderedNeedsOnnx { perception: String },
    #[error(transparent)]
    Perception(#[from] crate::sim::perception::ModelError),
    #[error(transparent)]
    Mission(#[from] crate::mission::MissionError),
    #[cfg(feature = "onnx")]
    #[error("setting up the rendered camera: {0}")]
    RenderedCamera(#[from] crate::onnx_runtime::OnnxError),
    #[error(transparent)]
    FloorPlan(#[from] crate::floorplan::FloorPlanError),
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitError),
}

/// One sampled episode.
#[derive(Clone, Debug, Serialize)]
pub struct Episode {
    pub index: usize,
    pub seed: u64,
    pub goal: String,
    pub start_node: usize,
}

/// Samples `count` episodes: a goal place with a route node, and a start node that can
/// reach it and is not already at it. Deterministic per seed.
pub fn sample_episodes(plan: &FloorPlan, count: usize, seed: u64) -> Vec<Episode> {
    let goals: Vec<usize> = (0..plan.places.len())
        .filter(|&p| !plan.places[p].access_nodes.is_empty())
        .collect();
    if goals.is_empty() {
        return Vec::new();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let route: Vec<usize> = plan.route_nodes().collect();
    let mut out = Vec::with_capacity(count);
    let mut tries = 0;
    while out.len() < count && tries < count * 50 {
        tries += 1;
        let p = goals[rng.random_range(0..goals.len())];
        let d = plan.distances_to(&plan.namesake_access_nodes(p));
        let start = route[rng.random_range(0..route.len())];
        // The goal's name must resolve to this place or a namesake (maps repeat names:
        // a goal so named is whichever is nearest).
        let resolves = plan.find_place(&plan.places[p].name).is_some_and(|(q, _)| {
            crate::cue::normalize_place_name(&plan.places[q].name)
                == crate::cue::normalize_place_name(&plan.places[p].name)
        });
        if d[start].is_finite() && d[start] > 0.0 && resolves {
            out.push(Episode {
                index: out.len(),
                seed: seed.wrapping_mul(1_000_003).wrapping_add(out.len() as u64),
                goal: plan.places[p].name.clone(),
                start_node: start,
            });
        }
    }
    out
}

/// Runs episodes in parallel on all cores; results are in episode order.
pub fn run_episodes(
    plan: &Arc<FloorPlan>,
    tree: &Behavior<Action>,
    episodes: &[Episode],
    strategy: Strategy,
    perception: &str,
    sensors: Sensors,
    max_time_s: f64,
) -> Result<Vec<MissionReport>, BenchError> {
    run_episodes_reporting(
        plan,
        tree,
        &EpisodeSetup {
            episodes,
            strategy,
            perception,
            sensors,
            max_time_s,
            fault: None,
            read_every_board: false,
            opening_errors: OpeningErrorRates::default(),
            plates: crate::sim::plates::PlateModel::default(),
        },
        &|| {},
    )
}

/// What a batch of episodes runs with.
pub struct EpisodeSetup<'a> {
    pub episodes: &'a [Episode],
    pub strategy: Strategy,
    pub perception: &'a str,
    pub sensors: Sensors,
    pub max_time_s: f64,
    /// A robot fault in every episode, striking at 30% of the shortest way's driving time
    /// (at least 5 s in), so it meets the robot under way.
    pub fault: Option<crate::sim::faults::RobotFaultKind>,
    /// `signs` reads every board, also once it is sure where it is
    /// ([`crate::mission::MissionConfig::skip_boards_when_sure`]).
    pub read_every_board: bool,
    /// Opening error rates instead of the noisy sensors' defaults (`noisy` only: the
    /// laser's misses and false ways come from the geometry).
    pub opening_errors: OpeningErrorRates,
    /// Which doors carry plates (`sim::plates`).
    pub plates: crate::sim::plates::PlateModel,
}

/// Opening error rates for a robustness study (`bench --opening-miss/--opening-spurious`):
/// the share of corridors a junction does not show, and the chance it shows one that is
/// not there. `None` keeps [`crate::sim::SensorNoise::DEFAULT`]'s rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OpeningErrorRates {
    pub miss: Option<f64>,
    pub spurious: Option<f64>,
}

/// When a bench episode's fault strikes: 30% of the way, at the simulator's speed.
pub fn fault_time_s(shortest_m: f64, speed_mps: f64) -> f64 {
    ((0.3 * shortest_m / speed_mps.max(1e-9)).max(5.0) * 10.0).round() / 10.0
}

/// [`run_episodes`], calling `episode_done` as each episode ends (from the worker threads),
/// for a progress bar.
pub fn run_episodes_reporting(
    plan: &Arc<FloorPlan>,
    tree: &Behavior<Action>,
    setup: &EpisodeSetup<'_>,
    episode_done: &(dyn Fn() + Sync),
) -> Result<Vec<MissionReport>, BenchError> {
    Ok(run_episodes_costed(plan, tree, setup, episode_done)?
        .into_iter()
        .map(|run| run.report)
        .collect())
}

/// What one episode cost in wall-clock time: the whole mission, and its belief updates.
/// Kept beside the report, not in it (reports are the same on every run of a seed).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EpisodeCost {
    pub wall_s: f64,
    pub belief_updates: usize,
    pub belief_update_s: f64,
}

/// One episode's report and cost.
pub struct EpisodeRun {
    pub report: MissionReport,
    pub cost: EpisodeCost,
    /// Classified before the report's events and trajectory are dropped.
    pub failure: Option<FailureClass>,
}

/// [`run_episodes_reporting`], with each episode's wall-clock cost.
pub fn run_episodes_costed(
    plan: &Arc<FloorPlan>,
    tree: &Behavior<Action>,
    setup: &EpisodeSetup<'_>,
    episode_done: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeRun>, BenchError> {
    run_episodes_until(
        plan,
        tree,
        setup,
        episode_done,
        &std::sync::atomic::AtomicBool::new(false),
    )
}

/// [`run_episodes_costed`] until `stop` is set: episodes not started by then are left
/// out (the ones under way finish), so a stopped bench keeps what it finished, in order.
pub fn run_episodes_until(
    plan: &Arc<FloorPlan>,
    tree: &Behavior<Action>,
    setup: &EpisodeSetup<'_>,
    episode_done: &(dyn Fn() + Sync),
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Vec<EpisodeRun>, BenchError> {
    let EpisodeSetup {
        episodes,
        strategy,
        perception,
        sensors,
        max_time_s,
        fault,
        read_every_board,
        opening_errors,
        plates,
    } = *setup;
    // `rendered+PARSER`: camera frames rendered and the real chain run on them, the crops
    // read by PARSER (offline: no network).
    let (rendered, parser) = match perception.strip_prefix("rendered+") {
        Some(parser) => (true, parser),
        None => (false, perception),
    };
    if rendered && !cfg!(feature = "onnx") {
        return Err(BenchError::RenderedNeedsOnnx {
            perception: perception.to_string(),
        });
    }
    perception_by_name(parser)?;
    episodes
        .par_iter()
        .filter(|_| !stop.load(std::sync::atomic::Ordering::SeqCst))
        .map(|e| {
            let mut perception_model = perception_by_name(parser)?;
            perception_model.know_places(&plan.place_names());
            let heading = default_heading_rad(plan, e.start_node);
            let mut sim_config = SimConfig {
                plates,
                ..SimConfig::default()
            };
            sensors.apply(&mut sim_config);
            if let Some(miss) = opening_errors.miss {
                sim_config.sensors.opening_miss = miss;
            }
            if let Some(spurious) = opening_errors.spurious {
                sim_config.sensors.opening_spurious = spurious;
            }
            // Big real graphs have walks longer than the default limit allows.
            let shortest_m = plan.travel_distances_to(
                &plan.namesake_access_nodes(crate::mission::resolve_goal(plan, &e.goal)?),
            )[e.start_node];
            sim_config.fault = fault.map(|kind| crate::sim::faults::RobotFault {
                kind,
                at_s: fault_time_s(shortest_m, sim_config.speed_mps),
            });
            let world = SimWorld::new(
                Arc::clone(plan),
                sim_config,
                e.start_node,
                heading,
                e.seed,
                perception_model,
            );
            #[cfg(feature = "onnx")]
            let world = if rendered {
                let camera = crate::sim::rendered::RenderedCamera::new(
                    &crate::onnx_runtime::models_dir(),
                    plan.place_names(),
                    None,
                )?;
                world.with_rendered_camera(camera)
            } else {
                world
            };
            let mut config = MissionConfig::new(&e.goal, e.start_node);
            config.seed = e.seed;
            config.strategy = strategy;
            config.start_yaw_deg = heading.to_degrees();
            config.perception = perception.to_string();
            config.max_time_s = episode_time_limit_s(max_time_s, shortest_m);
            if read_every_board {
                config.skip_boards_when_sure = crate::mission::READ_EVERY_BOARD;
            }
            let started = std::time::Instant::now();
            let mission = Mission::new(Arc::clone(plan), world, config)?;
            let outcome = mission.run(tree);
            let cost = EpisodeCost {
                wall_s: started.elapsed().as_secs_f64(),
                belief_updates: outcome.belief_cost.updates,
                belief_update_s: outcome.belief_cost.total_s,
            };
            let mut report = outcome.report;
            let failure = classify_failure(&report);
            // Keep benchmark output small.
            report.trajectory.clear();
            report.events.clear();
            episode_done();
            Ok(EpisodeRun {
                report,
                cost,
                failure,
            })
        })
        .collect()
}

/// The simulated time an episode gets: the bench's limit, or 5 times its shortest way's
/// length in seconds where that is more (big real graphs have long walks).
pub fn episode_time_limit_s(max_time_s: f64, shortest_m: f64) -> f64 {
    // Within what a mission takes (a plan's edge costs, not the flag, made it larger).
    let most_s = crate::mission::MAX_TICKS * 0.1;
    max_time_s.max(5.0 * shortest_m).min(most_s)
}

/// Aggregates of one map and strategy.
#[derive(Clone, Debug, Serialize)]
pub struct BenchSummary {
    pub map: String,
    pub strategy: String,
    pub perception: String,
    /// `noisy` or `ideal` simulated sensors.
    pub sensors: String,
    pub episodes: usize,
    pub success_rate: f64,
    pub mean_spl: f64,
    pub mean_path_over_shortest: f64,
    pub mean_signs_read: f64,
    pub mean_sim_time_s: f64,
    /// Median of `localized_after_signs` over episodes that localized.
    pub localized_after_signs_median: Option<f64>,
    /// Among episodes that localized, the share a board's update localized (the rest:
    /// junctions, plates).
    pub localized_by_boards_rate: Option<f64>,
    /// Episodes whose belief passed the threshold with a wrong hypothesis.
    pub wrong_localization_rate: f64,
    /// Episodes that ran out of time.
    pub time_capped_rate: f64,
    /// Episodes that declared arrival where the world's truth says the goal is not.
    pub false_arrivals: usize,
    /// Episodes whose top hypothesis was right (3 m, 45 deg) once at most two signs had
    /// been read, among episodes with a belief.
    pub correct_after_two_signs_rate: Option<f64>,
    /// Wall-clock cost, where the episodes were timed ([`with_costs`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<CostSummary>,
}

/// Wall-clock cost of a row's episodes on this machine (noisy; quote medians).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CostSummary {
    /// Median wall-clock time of one episode, milliseconds.
    pub median_episode_ms: f64,
    /// Mean wall-clock time of one junction update of the belief, milliseconds (`None`:
    /// no episode kept a belief).
    pub mean_belief_update_ms: Option<f64>,
}

/// Adds the episodes' cost to their summary.
pub fn with_costs(mut summary: BenchSummary, costs: &[EpisodeCost]) -> BenchSummary {
    let updates: usize = costs.iter().map(|c| c.belief_updates).sum();
    let update_s: f64 = costs.iter().map(|c| c.belief_update_s).sum();
    summary.cost =
        median(costs.iter().map(|c| c.wall_s * 1000.0).collect()).map(|ms| CostSummary {
            median_episode_ms: ms,
            mean_belief_update_ms: (updates > 0).then(|| update_s * 1000.0 / updates as f64),
        });
    summary
}

pub fn summarize(
    map: &str,
    strategy: Strategy,
    perception: &str,
    sensors: Sensors,
    reports: &[MissionReport],
) -> BenchSummary {
    let n = reports.len().max(1) as f64;
    let successes: Vec<&MissionReport> = reports.iter().filter(|r| r.success).collect();
    BenchSummary {
        map: map.to_string(),
        strategy: strategy.name().to_string(),
        perception: perception.to_string(),
        sensors: sensors.name().to_string(),
        episodes: reports.len(),
        success_rate: successes.len() as f64 / n,
        mean_spl: reports.iter().map(|r| r.spl).sum::<f64>() / n,
        mean_path_over_shortest: if successes.is_empty() {
            f64::NAN
        } else {
            successes
                .iter()
                .map(|r| r.path_length_m / r.shortest_path_m.max(1e-9))
                .sum::<f64>()
                / successes.len() as f64
        },
        mean_signs_read: reports.iter().map(|r| r.signs_read as f64).sum::<f64>() / n,
        mean_sim_time_s: reports.iter().map(|r| r.sim_time_s).sum::<f64>() / n,
        localized_by_boards_rate: {
            let by: Vec<&str> = reports
                .iter()
                .filter_map(|r| r.localized_by.as_deref())
                .collect();
            (!by.is_empty())
                .then(|| by.iter().filter(|&&b| b == "boards").count() as f64 / by.len() as f64)
        },
        localized_after_signs_median: median(
            reports
                .iter()
                .filter_map(|r| r.localized_after_signs.map(|v| v as f64))
                .collect(),
        ),
        wrong_localization_rate: reports
            .iter()
            .filter(|r| r.localized_correctly == Some(false))
            .count() as f64
            / n,
        time_capped_rate: reports
            .iter()
            .filter(|r| r.stop_reason == crate::mission::report::StopReason::Timeout)
            .count() as f64
            / n,
        false_arrivals: reports
            .iter()
            .filter(|r| r.stop_reason == crate::mission::report::StopReason::WrongArrival)
            .count(),
        correct_after_two_signs_rate: {
            let judged: Vec<bool> = reports.iter().filter_map(correct_after_two_signs).collect();
            (!judged.is_empty())
                .then(|| judged.iter().filter(|c| **c).count() as f64 / judged.len() as f64)
        },
        cost: None,
    }
}

/// Whether the belief's top hypothesis was right at the last update with at most two
/// signs read (the quality bar of the floor-plan localization).
pub fn correct_after_two_signs(report: &MissionReport) -> Option<bool> {
    report
        .belief
        .iter()
        .rev()
        .find(|b| b.signs_read <= 2)
        .and_then(|b| b.correct)
}

pub use crate::stats::percentile;

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[m]
    } else {
        (v[m - 1] + v[m]) / 2.0
    })
}

/// Why an episode failed, in the classes the generated benchmark reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureClass {
    /// Out of time while going round in circles: the true path came back to one spot
    /// again and again.
    Livelock,
    /// Out of time otherwise (a long search).
    TimeCap,
    /// `mapless` out of time or ways without having read a cue naming the goal: no
    /// board it read showed the way (the signage's share of a miss, or the search's).
    GoalNeverSigned,
    /// `mapless` out of time or ways after reading a cue naming the goal: the chain of
    /// boards broke (an unsigned junction, an arrow taken down the wrong way).
    ChainBroken,
    /// Gave up: the robot ran out of ways to try.
    DeadEnd,
    /// Declared arrival where the goal is not.
    WrongArrival,
    /// Anything else (errors, interruptions).
    Other,
}

impl FailureClass {
    pub fn name(self) -> &'static str {
        match self {
            FailureClass::Livelock => "livelock",
            FailureClass::TimeCap => "time cap",
            FailureClass::GoalNeverSigned => "goal never signed",
            FailureClass::ChainBroken => "chain broken",
            FailureClass::DeadEnd => "dead end",
            FailureClass::WrongArrival => "wrong arrival",
            FailureClass::Other => "other",
        }
    }
}

/// Returns to one 2 m cell of the true path that make a time-out a livelock.
const LIVELOCK_RETURNS: usize = 6;

/// The failure class of an episode; `None` when it succeeded.
pub fn classify_failure(report: &MissionReport) -> Option<FailureClass> {
    use crate::mission::report::{EventKind, StopReason};
    if report.success {
        return None;
    }
    let declared_arrival = report.events.iter().any(|e| e.kind == EventKind::Arrived);
    let search = |class: FailureClass| match report.strategy.as_str() {
        "mapless" if report.read_a_cue_naming_the_goal() => FailureClass::ChainBroken,
        "mapless" => FailureClass::GoalNeverSigned,
        _ => class,
    };
    Some(match report.stop_reason {
        StopReason::WrongArrival => FailureClass::WrongArrival,
        _ if declared_arrival => FailureClass::WrongArrival,
        StopReason::Timeout | StopReason::Livelock => {
            if most_returns_to_one_cell(&report.trajectory) >= LIVELOCK_RETURNS
                || report.stop_reason == StopReason::Livelock
            {
                FailureClass::Livelock
            } else {
                search(FailureClass::TimeCap)
            }
        }
        StopReason::GaveUp => search(FailureClass::DeadEnd),
        _ => FailureClass::Other,
    })
}

/// How many separate times the path entered its most visited 2 m cell.
fn most_returns_to_one_cell(trajectory: &[[f64; 3]]) -> usize {
    let mut entries: std::collections::HashMap<(i64, i64, i64), usize> = Default::default();
    let mut last = None;
    for p in trajectory {
        let cell = (
            (p[0] / 2.0).floor() as i64,
            (p[1] / 2.0).floor() as i64,
            p[2] as i64,
        );
        if last != Some(cell) {
            *entries.entry(cell).or_default() += 1;
            last = Some(cell);
        }
    }
    entries.values().copied().max().unwrap_or(0)
}

#[cfg(test)]
mod failure_class_tests {
    use super::*;

    #[test]
    fn back_and_forth_is_a_livelock_and_one_long_walk_is_not() {
        let forth: Vec<[f64; 3]> = (0..10).map(|i| [i as f64 * 2.0, 0.0, 0.0]).collect();
        let mut shuttle = Vec::new();
        for _ in 0..8 {
            shuttle.extend(forth.iter().copied());
            shuttle.extend(forth.iter().rev().copied());
        }
        assert!(most_returns_to_one_cell(&shuttle) >= LIVELOCK_RETURNS);
        let walk: Vec<[f64; 3]> = (0..200).map(|i| [i as f64, (i / 20) as f64, 0.0]).collect();
        assert!(most_returns_to_one_cell(&walk) < LIVELOCK_RETURNS);
    }
}
