//! Navigation benchmark: many missions with random starts and goals, in parallel, with
//! success rate and SPL per map and strategy.

use crate::bt::{Action, Behavior};
use crate::floorplan::FloorPlan;
use crate::mission::report::MissionReport;
use crate::mission::{default_heading_rad, Mission, MissionConfig, Strategy};
use crate::sim::perception::perception_by_name;
use crate::sim::{SimConfig, SimWorld};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;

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
        let d = plan.distances_to(&plan.places[p].access_nodes);
        let start = route[rng.random_range(0..route.len())];
        // Names the goal resolves to must be this place (maps may repeat names).
        let resolves = plan.find_place(&plan.places[p].name).map(|(q, _)| q) == Some(p);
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
    max_time_s: f64,
) -> Result<Vec<MissionReport>, String> {
    perception_by_name(perception)?;
    episodes
        .par_iter()
        .map(|e| {
            let perception_model = perception_by_name(perception)?;
            let heading = default_heading_rad(plan, e.start_node);
            let world = SimWorld::new(
                Arc::clone(plan),
                SimConfig::default(),
                e.start_node,
                heading,
                e.seed,
                perception_model,
            );
            let mut config = MissionConfig::new(&e.goal, e.start_node);
            config.seed = e.seed;
            config.strategy = strategy;
            config.perception = perception.to_string();
            // Big real graphs have walks longer than the default limit allows.
            let shortest_m = plan.distances_to(
                &plan.places
                    [crate::mission::resolve_goal(plan, &e.goal).map_err(|err| err.to_string())?]
                .access_nodes,
            )[e.start_node];
            config.max_time_s = max_time_s.max(5.0 * shortest_m);
            let mission =
                Mission::new(Arc::clone(plan), world, config).map_err(|err| err.to_string())?;
            let mut report = mission.run(tree).report;
            // Keep benchmark output small.
            report.trajectory.clear();
            report.events.clear();
            Ok(report)
        })
        .collect()
}

/// Aggregates of one map and strategy.
#[derive(Clone, Debug, Serialize)]
pub struct BenchSummary {
    pub map: String,
    pub strategy: String,
    pub perception: String,
    pub episodes: usize,
    pub success_rate: f64,
    pub mean_spl: f64,
    pub mean_path_over_shortest: f64,
    pub mean_signs_read: f64,
    pub mean_sim_time_s: f64,
}

pub fn summarize(
    map: &str,
    strategy: Strategy,
    perception: &str,
    reports: &[MissionReport],
) -> BenchSummary {
    let n = reports.len().max(1) as f64;
    let successes: Vec<&MissionReport> = reports.iter().filter(|r| r.success).collect();
    BenchSummary {
        map: map.to_string(),
        strategy: strategy.name().to_string(),
        perception: perception.to_string(),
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
    }
}
