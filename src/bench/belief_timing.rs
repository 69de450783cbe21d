//! Timing the belief on big plans: a synthetic grid floor plan and the median and 90th
//! percentile wall time of its updates (`bench --belief-timing`).

use super::BenchError;
use crate::floorplan::FloorPlan;
use serde::Serialize;
use std::sync::Arc;

/// Largest synthetic building timed: the plan and the belief over it are held in memory,
/// and each size is updated 60 times.
pub(crate) const MAX_SYNTHETIC_NODES: usize = 1_000_000;

/// A square grid floor plan of about `nodes` junctions 10 m apart, with a named place
/// every 37th node: for timing the belief on big plans.
pub fn synthetic_grid_plan(nodes: usize) -> Result<FloorPlan, BenchError> {
    crate::limits::count("--belief-timing", nodes, 4, MAX_SYNTHETIC_NODES)?;
    let side = (nodes as f64).sqrt().ceil().max(2.0) as i64;
    let mut features = Vec::new();
    let id = |x: i64, y: i64| y * side + x + 1;
    for y in 0..side {
        for x in 0..side {
            let mut meta = serde_json::json!({});
            if (id(x, y)) % 37 == 0 {
                meta = serde_json::json!({"name": format!("Room {}", id(x, y))});
            }
            features.push(serde_json::json!({"type": "Feature", "properties": {"id": id(x, y), "metadata": meta},
                "geometry": {"type": "Point", "coordinates": [x as f64 * 10.0, y as f64 * 10.0]}}));
        }
    }
    let mut edge_id = side * side + 10;
    for y in 0..side {
        for x in 0..side {
            for (dx, dy) in [(1, 0), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= side || ny >= side {
                    continue;
                }
                for (a, b) in [(id(x, y), id(nx, ny)), (id(nx, ny), id(x, y))] {
                    edge_id += 1;
                    features.push(serde_json::json!({"type": "Feature", "properties": {"id": edge_id, "startid": a, "endid": b},
                        "geometry": {"type": "LineString", "coordinates": []}}));
                }
            }
        }
    }
    let text = serde_json::json!({"type": "FeatureCollection", "name": format!("grid-{}", side * side), "features": features}).to_string();
    Ok(crate::floorplan::parse_floor_plan(&text, "grid")?)
}

/// Median and 90th percentile wall time (ms) of belief updates on a plan: one motion and
/// openings update per junction move, one sign update with `cues` cues.
#[derive(Clone, Debug, Serialize)]
pub struct BeliefTiming {
    pub map: String,
    pub route_nodes: usize,
    pub hypotheses: usize,
    pub motion_ms_median: f64,
    pub motion_ms_p90: f64,
    pub openings_ms_median: f64,
    pub openings_ms_p90: f64,
    pub sign_ms_median: f64,
    pub sign_ms_p90: f64,
}

pub fn time_belief_updates(plan: &Arc<FloorPlan>, repeats: usize) -> BeliefTiming {
    use crate::cue::{Cue, Direction};
    use crate::topomap::belief::{Belief, SeenOpening, YAW_BINS};
    use std::time::Instant;
    let mut belief = Belief::uniform(Arc::clone(plan));
    let names: Vec<Cue> = plan
        .places
        .iter()
        .take(6)
        .map(|p| Cue::text(&p.name, Direction::Left))
        .collect();
    let cues: Vec<(Cue, Vec<f64>)> = names.into_iter().map(|c| (c, vec![90.0])).collect();
    let openings = [SeenOpening::corridor(0.0), SeenOpening::corridor(90.0)];
    let (mut motion, mut open, mut sign) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..repeats.max(1) {
        let t = Instant::now();
        belief.motion_update([10.0, (i % 3) as f64], 0);
        motion.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        belief.openings_update(&openings);
        open.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        belief.sign_update(&cues);
        sign.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let pct = |v: &mut Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q).round() as usize]
    };
    let route_nodes = plan.route_nodes().count();
    BeliefTiming {
        map: plan.name.clone(),
        route_nodes,
        hypotheses: route_nodes * YAW_BINS,
        motion_ms_median: pct(&mut motion, 0.5),
        motion_ms_p90: pct(&mut motion, 0.9),
        openings_ms_median: pct(&mut open, 0.5),
        openings_ms_p90: pct(&mut open, 0.9),
        sign_ms_median: pct(&mut sign, 0.5),
        sign_ms_p90: pct(&mut sign, 0.9),
    }
}
