//! Global localization against the floor plan: a discrete Bayes filter over
//! (route node, yaw of the odometry frame in the map), 10 degree bins.
//!
//! Observation models:
//! - **motion**: the odometry displacement between two junctions, turned into the map by
//!   the hypothesis' yaw, must match the displacement between the hypothesised nodes
//!   (any node within two walkable hops, so servo detours that rejoin elsewhere fit);
//! - **openings**: the corridors seen leaving a junction must match the node's walkable
//!   edges turned by the yaw;
//! - **signs**: a cue's bearing, turned into the map, should agree with the first edge of
//!   the shortest walkable path from the node to the named place; a locational cue says
//!   the place is here. Each cue may be misread (`CUE_MISREAD`) and a whole reading may be
//!   junk (`READING_JUNK`), so one bad sign cannot wipe out the true hypothesis;
//! - **plates**: a door plate read at a node says the node is that place's.
//!
//! After every update a little uniform mass is mixed back in, so the filter can recover
//! from a run of bad evidence.
//!
//! Its unit tests (each update checked against a hand-worked case) are in
//! `belief/tests.rs`.

use crate::floorplan::FloorPlan;
use crate::geometry::{bearing_difference_deg, wrap_deg, Map, Odom, Transform};
use serde::Serialize;
use sign::PlaceBearings;
use std::collections::BTreeMap;
use std::sync::Arc;

pub const YAW_BINS: usize = 36;
const BIN_DEG: f64 = 360.0 / YAW_BINS as f64;
/// Probability that one cue is misread (wrong direction, wrong name, invented).
const CUE_MISREAD: f64 = 0.15;
/// Probability that a whole reading carries no information.
const READING_JUNK: f64 = 0.02;
/// A move whose squared miss exceeds this many times twice the motion's variance is
/// left out of the motion update: its weight, exp(-50) (2e-22) of the mass it comes
/// from, is below rounding next to the mass mixed back ([`RECOVERY`]).
const MOTION_NEGLIGIBLE: f64 = 50.0;
/// ... while the moves kept carry at least this much of the mass (the motion fits some
/// hypothesis); otherwise every move is weighed.
const MOTION_EXPLAINED: f64 = 1e-3;
/// Uniform mass mixed back after each update.
const RECOVERY: f64 = 1e-4;
/// Mass on one (node, yaw +- 1 bin) needed to call the robot localized.
pub const LOCALIZED_THRESHOLD: f64 = 0.7;

/// A plate read from a node names a door within this many metres of it (straight line):
/// a camera reads plates from 2-4 m.
pub const PLATE_READ_M: f64 = 4.0;

/// Where a junction stop leaves the robot against the plan's node, however short the
/// move (metres, 1 sigma of the motion update) ...
///
/// Why not more: at 1.5 m, after a 2 m move a door 2 m from the right one (the offices
/// along an imported university corridor) kept half the right one's weight, so the
/// belief at a room's door stayed near 0.55 and a goal with no plate to read, which
/// takes a sure 0.8, was walked past until time ran out (`oracle` 0.87 on the APB
/// building, 1.000 now). At 0.7 m that door keeps 0.09, and a stop half a metre off its
/// node still keeps 0.86; generated buildings and the fixture maps are unchanged.
const STOP_SIGMA_M: f64 = 0.7;
/// ... plus this much per metre moved (odometry drift, and a yaw bin's width swinging
/// the predicted end sideways).
const DRIFT_SIGMA_PER_M: f64 = 0.1;
/// The likelihood of a plate's reading where no door of its place is near (a stale plate,
/// a misread one, a namesake).
pub const PLATE_ELSEWHERE: f64 = 0.1;
/// A reading is weighed against the plan once the belief is this sure of the pose.
pub const SUSPECT_CONFIDENCE: f64 = 0.9;
/// Below this share of a reading's cues agreeing with the plan (over the belief's mass),
/// with at least two cues naming places of the plan, the board is suspect.
pub const SUSPECT_AGREEMENT: f64 = 0.34;

/// A pose is plausible for the suspect check while it holds at least this share of the
/// most probable pose's mass.
pub const PLAUSIBLE_SHARE: f64 = 0.1;
/// A discounted reading's likelihood is raised to this power (1: weighed in fully).
pub const DISCOUNTED_WEIGHT: f64 = 0.25;

/// What a sign reading did to the belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SignVerdict {
    /// No cue named a place of the plan: nothing to weigh.
    NothingKnown,
    /// Weighed in; `agreement` is the share of cues the plan agreed with, averaged over
    /// the belief before the update.
    Applied { agreement: f64 },
    /// The belief was sure of the pose and the cues disagree with the plan there: the
    /// board lies (moved, renovated, misprinted) or was misread, and is left out.
    Suspect { agreement: f64 },
    /// The belief was not sure of the pose yet, and no pose it still holds plausible
    /// agrees with even a third of the cues (`best_agreement`): the board disagrees with
    /// the evidence before it. Weighed in weakly ([`DISCOUNTED_WEIGHT`]), not left out:
    /// the earlier evidence may be the wrong one.
    Discounted { best_agreement: f64 },
}

/// The belief's best guess.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hypothesis {
    /// Index into `FloorPlan::nodes`.
    pub node: usize,
    pub node_id: i64,
    /// Yaw of the odometry frame in the map, degrees.
    pub yaw_deg: f64,
    /// Mass on this node with the yaw within one bin.
    pub probability: f64,
}

pub struct Belief {
    plan: Arc<FloorPlan>,
    route: Vec<usize>,
    index_of: BTreeMap<usize, usize>,
    /// The moves into each route node (by route index): from every route node within two
    /// walkable hops of it, in ascending order of that node (see [`Move`]).
    moves_into: Vec<Vec<Move>>,
    /// `prob[r * YAW_BINS + b]`.
    prob: Vec<f64>,
    /// The distinct lists of bearings (map frame) of the walkable edges leaving a route
    /// node, and each route node's list by index: corridors on a building's few axes
    /// share their lists, so the openings' likelihood is worked out once a list.
    edge_bearings: Vec<Vec<f64>>,
    edge_bearings_of: Vec<usize>,
    /// Distances and path bearings towards each cue target met so far (a target: the
    /// sorted doors of a place, or of every room of a range).
    bearings: BTreeMap<Vec<usize>, PlaceBearings>,
}

/// A move into a route node from `from` (a route index) within two walkable hops:
/// the displacement in the map, its length and the levels it changes by.
#[derive(Clone, Copy)]
struct Move {
    from: usize,
    dx_m: f64,
    dy_m: f64,
    distance_m: f64,
    levels: i64,
}

/// One motion update's odometry: the move turned into the map by each yaw bin, its
/// length, the levels ridden, and twice the variance of where it ends.
struct Motion<'a> {
    turned: &'a [[f64; 2]; YAW_BINS],
    length_m: f64,
    level_change: i64,
    two_sigma2: f64,
}

/// A corridor seen leaving the junction, odometry frame.
#[derive(Clone, Copy, Debug)]
pub struct SeenOpening {
    pub bearing_deg: Option<f64>,
    /// Levels the opening changes by (lifts and stairs), 0 for a corridor.
    pub level_change: i64,
}

impl SeenOpening {
    /// A corridor (no level change) seen at `bearing_deg`, odometry frame.
    pub fn corridor(bearing_deg: f64) -> SeenOpening {
        SeenOpening {
            bearing_deg: Some(bearing_deg),
            level_change: 0,
        }
    }
}

impl Belief {
    /// A uniform belief over every route node and yaw: the robot knows neither where it
    /// is nor on which level.
    pub fn uniform(plan: Arc<FloorPlan>) -> Belief {
        Self::uniform_over(plan, None)
    }

    /// A uniform belief over the route nodes of `level` (a robot told its floor).
    pub fn uniform_on_level(plan: Arc<FloorPlan>, level: i64) -> Belief {
        Self::uniform_over(plan, Some(level))
    }

    /// All mass on one node and yaw: a robot told where it starts (the `oracle`).
    pub fn known(plan: Arc<FloorPlan>, node: usize, yaw_deg: f64) -> Belief {
        let mut b = Self::uniform_over(plan, None);
        b.prob.iter_mut().for_each(|p| *p = 0.0);
        if let Some(&r) = b.index_of.get(&node) {
            let bin = ((wrap_deg(yaw_deg) + 360.0) / BIN_DEG).round() as usize % YAW_BINS;
            b.prob[r * YAW_BINS + bin] = 1.0;
        } else {
            let n = b.prob.len().max(1) as f64;
            b.prob.iter_mut().for_each(|p| *p = 1.0 / n);
        }
        b
    }

    fn uniform_over(plan: Arc<FloorPlan>, level: Option<i64>) -> Belief {
        let route: Vec<usize> = plan
            .route_nodes()
            .filter(|&n| level.is_none_or(|l| plan.nodes[n].level == l))
            .collect();
        let all_route: Vec<usize> = plan.route_nodes().collect();
        let index_of: BTreeMap<usize, usize> =
            all_route.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        let mut moves_into: Vec<Vec<Move>> = vec![Vec::new(); all_route.len()];
        for (r, &n) in all_route.iter().enumerate() {
            let mut set = vec![n];
            for e in plan.outgoing_walkable(n) {
                let m = plan.edge_end(e);
                set.push(m);
                for f in plan.outgoing_walkable(m) {
                    set.push(plan.edge_end(f));
                }
            }
            set.sort_unstable();
            set.dedup();
            let from = &plan.nodes[n];
            for m in set {
                let Some(&q) = index_of.get(&m) else {
                    continue;
                };
                let to = &plan.nodes[m];
                let (dx_m, dy_m) = (to.x_m - from.x_m, to.y_m - from.y_m);
                moves_into[q].push(Move {
                    from: r,
                    dx_m,
                    dy_m,
                    distance_m: dx_m.hypot(dy_m),
                    levels: to.level - from.level,
                });
            }
        }
        let mut prob = vec![0.0; all_route.len() * YAW_BINS];
        let on_level: Vec<usize> = route
            .iter()
            .filter_map(|n| index_of.get(n).copied())
            .collect();
        let p = 1.0 / (on_level.len().max(1) * YAW_BINS) as f64;
        for r in on_level {
            for b in 0..YAW_BINS {
                prob[r * YAW_BINS + b] = p;
            }
        }
        let mut edge_bearings: Vec<Vec<f64>> = Vec::new();
        let mut list_of_bits: BTreeMap<Vec<u64>, usize> = BTreeMap::new();
        let edge_bearings_of = all_route
            .iter()
            .map(|&n| {
                let bearings: Vec<f64> = plan
                    .outgoing_walkable(n)
                    .into_iter()
                    .filter_map(|e| plan.edge_bearing_deg(e))
                    .collect();
                let bits = bearings.iter().map(|b| b.to_bits()).collect();
                *list_of_bits.entry(bits).or_insert_with(|| {
                    edge_bearings.push(bearings);
                    edge_bearings.len() - 1
                })
            })
            .collect();
        Belief {
            plan,
            route: all_route,
            index_of,
            moves_into,
            prob,
            edge_bearings,
            edge_bearings_of,
            bearings: BTreeMap::new(),
        }
    }

    fn yaw_deg(bin: usize) -> f64 {
        bin as f64 * BIN_DEG
    }

    /// The junction moved from one node to another: `odom_delta` is the displacement in
    /// the odometry frame, `level_change` the levels the robot rode up (or down).
    pub fn motion_update(&mut self, odom_delta: [f64; 2], level_change: i64) {
        let length_m = odom_delta[0].hypot(odom_delta[1]);
        let sigma = STOP_SIGMA_M + DRIFT_SIGMA_PER_M * length_m;
        let two_sigma2 = 2.0 * sigma * sigma;
        // Each yaw bin's map_from_odom turns the odometry's motion into the map.
        let turned: [[f64; 2]; YAW_BINS] = std::array::from_fn(|b| {
            let map_from_odom =
                Transform::<Map, Odom>::new(0.0, 0.0, Self::yaw_deg(b).to_radians());
            let (x, y) = map_from_odom.direction(odom_delta[0], odom_delta[1]);
            [x, y]
        });
        let motion = Motion {
            turned: &turned,
            length_m,
            level_change,
            two_sigma2,
        };
        let next = self.moved(&motion, MOTION_NEGLIGIBLE * two_sigma2);
        let total: f64 = next.iter().sum();
        // Where the moves kept explain the motion, what was left out is below rounding;
        // where they do not, the update weighs every move, as the filter always did.
        self.prob = if total >= MOTION_EXPLAINED {
            next
        } else {
            self.moved(&motion, f64::INFINITY)
        };
        self.finish_update();
    }

    /// The motion update's new mass, gathered into each (node, yaw) from the moves into
    /// it, leaving out the moves whose squared miss exceeds `negligible_d2` (m^2).
    ///
    /// Why gathered, not spread from each hypothesis: each new cell is summed by one
    /// loop in ascending order of the node it came from, the order spreading added in,
    /// and the yaw bins run innermost over contiguous cells.
    fn moved(&self, motion: &Motion<'_>, negligible_d2: f64) -> Vec<f64> {
        let mut next = vec![0.0; self.prob.len()];
        let gather = |(out, moves): (&mut [f64], &Vec<Move>)| {
            for mv in moves {
                if mv.levels != motion.level_change {
                    continue;
                }
                // No yaw brings the odometry's move nearer this move than their lengths
                // differ.
                let shortest_miss_m = mv.distance_m - motion.length_m;
                if shortest_miss_m * shortest_miss_m > negligible_d2 {
                    continue;
                }
                let from = &self.prob[mv.from * YAW_BINS..(mv.from + 1) * YAW_BINS];
                for ((cell, &p), u) in out.iter_mut().zip(from).zip(motion.turned) {
                    if p < 1e-12 {
                        continue;
                    }
                    let w = [mv.dx_m - u[0], mv.dy_m - u[1]];
                    let d2 = w[0] * w[0] + w[1] * w[1];
                    if d2 > negligible_d2 {
                        continue;
                    }
                    *cell += p * (-d2 / motion.two_sigma2).exp();
                }
            }
        };
        next.chunks_exact_mut(YAW_BINS)
            .zip(&self.moves_into)
            .for_each(gather);
        next
    }

    /// The corridors seen leaving the current junction.
    pub fn openings_update(&mut self, openings: &[SeenOpening]) {
        let seen: Vec<f64> = openings.iter().filter_map(|o| o.bearing_deg).collect();
        if seen.is_empty() {
            return;
        }
        let likelihoods: Vec<[f64; YAW_BINS]> = self
            .edge_bearings
            .iter()
            .map(|edges| {
                std::array::from_fn(|b| {
                    let yaw = Self::yaw_deg(b);
                    let mut l = 1.0;
                    for &o in &seen {
                        let best = edges
                            .iter()
                            .map(|&e| bearing_difference_deg(e, o + yaw))
                            .fold(180.0, f64::min);
                        l *= 0.05 + (-(best * best) / (2.0 * 15.0 * 15.0)).exp();
                    }
                    if edges.len() != seen.len() {
                        l *= 0.2;
                    }
                    l
                })
            })
            .collect();
        for (cells, &list) in self
            .prob
            .chunks_exact_mut(YAW_BINS)
            .zip(&self.edge_bearings_of)
        {
            for (p, l) in cells.iter_mut().zip(&likelihoods[list]) {
                if *p >= 1e-15 {
                    *p *= l;
                }
            }
        }
        self.finish_update();
    }

    /// Door plates read from the current node. A camera reads a plate from a few metres
    /// ([`PLATE_READ_M`]), so each says a door of that place is that near; a plate can be
    /// stale or of a room of the same name elsewhere, so one that agrees with no nearby
    /// door weighs [`PLATE_ELSEWHERE`], not nothing.
    pub fn plate_update(&mut self, names: &[String]) {
        let places: Vec<usize> = names
            .iter()
            .filter_map(|n| self.plan.find_place(n).map(|(p, _)| p))
            .collect();
        if places.is_empty() {
            return;
        }
        for r in 0..self.route.len() {
            let node = &self.plan.nodes[self.route[r]];
            let here = places.iter().all(|&p| {
                self.plan.places[p].access_nodes.iter().any(|&a| {
                    let door = &self.plan.nodes[a];
                    door.level == node.level
                        && (door.x_m - node.x_m).hypot(door.y_m - node.y_m) <= PLATE_READ_M
                })
            });
            let l = if here { 1.0 } else { PLATE_ELSEWHERE };
            for b in 0..YAW_BINS {
                self.prob[r * YAW_BINS + b] *= l;
            }
        }
        self.finish_update();
    }

    fn finish_update(&mut self) {
        let total: f64 = self.prob.iter().sum();
        let n = self.prob.len().max(1) as f64;
        if !(total.is_finite() && total > 0.0) {
            // Nothing explained the evidence: start over rather than divide by zero.
            self.prob.iter_mut().for_each(|p| *p = 1.0 / n);
            return;
        }
        for p in &mut self.prob {
            *p = (1.0 - RECOVERY) * (*p / total) + RECOVERY / n;
        }
    }

    /// Sum of all mass (1 up to rounding).
    pub fn total(&self) -> f64 {
        self.prob.iter().sum()
    }

    /// Probability of the hypothesis (node, yaw bin of `yaw_deg`), for tests.
    pub fn probability_of(&self, node: usize, yaw_deg: f64) -> f64 {
        let Some(&r) = self.index_of.get(&node) else {
            return 0.0;
        };
        let b = ((wrap_deg(yaw_deg) + 360.0) / BIN_DEG).round() as usize % YAW_BINS;
        self.prob[r * YAW_BINS + b]
    }

    /// The mass on each route node (summed over yaw), at least `min_probability`, most
    /// probable first.
    pub fn node_mass(&self, min_probability: f64) -> Vec<(usize, f64)> {
        let mut mass: Vec<(usize, f64)> = self
            .route
            .iter()
            .enumerate()
            .map(|(r, &n)| (n, self.prob[r * YAW_BINS..(r + 1) * YAW_BINS].iter().sum()))
            .filter(|&(_, p)| p >= min_probability)
            .collect();
        mass.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        mass
    }

    /// The most probable level and its mass (the robot is not told its level).
    pub fn level_estimate(&self) -> Option<(i64, f64)> {
        let mut by_level: BTreeMap<i64, f64> = BTreeMap::new();
        for (r, &n) in self.route.iter().enumerate() {
            let mass: f64 = self.prob[r * YAW_BINS..(r + 1) * YAW_BINS].iter().sum();
            *by_level.entry(self.plan.nodes[n].level).or_insert(0.0) += mass;
        }
        by_level
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    }

    /// The most probable node and yaw, with the mass on that node within one yaw bin.
    pub fn top(&self) -> Hypothesis {
        let (best, _) =
            self.prob
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |(bi, bp), (i, &p)| {
                    if p > bp {
                        (i, p)
                    } else {
                        (bi, bp)
                    }
                });
        let (r, b) = (best / YAW_BINS, best % YAW_BINS);
        let probability: f64 = [YAW_BINS - 1, 0, 1]
            .iter()
            .map(|d| self.prob[r * YAW_BINS + (b + d) % YAW_BINS])
            .sum();
        let node = self.route[r];
        Hypothesis {
            node,
            node_id: self.plan.nodes[node].id,
            yaw_deg: wrap_deg(Self::yaw_deg(b)),
            probability,
        }
    }
}

mod sign;
#[cfg(test)]
mod tests;
