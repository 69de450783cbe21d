//! The robot's own memory of the junctions it has stood at: where (odometry frame), the
//! ways it saw leaving each, which it took, which were blocked and where they led.
//!
//! No floor plan is involved: a junction is recognised again by the robot itself, from
//! its odometry (with a tolerance that grows with the distance driven since it was last
//! there, because odometry drifts) and its opening signature (the bearings of the ways it
//! sees). When the floor-plan belief is confident, the junction is linked to the plan's
//! node, and a later visit with the same confident node closes the loop even where
//! odometry has drifted beyond the tolerance.
//!
//! Its unit tests (recognition under drift, loop closure, frontier search) are in
//! `junctions/tests.rs`.

use crate::geometry::{bearing_difference_deg, Pose2};
use crate::world::Opening;
use serde::Serialize;

/// Two bearings closer than this are the same way.
const SAME_WAY_DEG: f64 = 35.0;
/// Position tolerance for recognising a junction: a base plus a share of the distance
/// driven since the last visit (odometry drift), capped.
const BASE_TOLERANCE_M: f64 = 2.0;
const DRIFT_SHARE: f64 = 0.05;
const MAX_TOLERANCE_M: f64 = 12.0;
/// Junctions remembered at most (a bound on memory; a mission visits far fewer).
const MAX_JUNCTIONS: usize = 100_000;

/// A way leaving a junction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Way {
    /// Odometry-frame bearing when first seen; `None` for a lift or stairs.
    pub bearing_deg: Option<f64>,
    pub level_change: i64,
    /// Times the robot set off along it.
    pub taken: u32,
    /// Taking it ended blocked.
    pub blocked: bool,
    /// The junction's `visits` when it was found blocked: a blocked way may be tried once
    /// more on a later visit ([`Junctions::may_retry_blocked`]).
    #[serde(skip)]
    pub blocked_on_visit: u32,
    /// The junction it leads to, once known (walked, or walked the other way).
    pub leads_to: Option<usize>,
    /// `leads_to` is only inferred from arriving the other way (the way pointing back
    /// along the arrival heading), not from driving it: where two ways leave at one
    /// bearing the inference can name the wrong one, and driving the other corrects it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub inferred: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Junction {
    pub id: usize,
    /// Odometry position at the first visit, metres.
    pub x_m: f64,
    pub y_m: f64,
    /// Level relative to the start (level changes the robot made).
    pub level: i64,
    pub ways: Vec<Way>,
    pub visits: u32,
    /// Odometer reading at the last visit, metres.
    #[serde(skip)]
    odometer_m: f64,
    /// The floor-plan node the belief was confident about here (index), if ever.
    #[serde(skip)]
    pub plan_node: Option<usize>,
}

/// Where the robot arrived: the junction and, for each opening seen, its way there.
#[derive(Clone, Debug, PartialEq)]
pub struct Arrival {
    pub junction: usize,
    /// `ways[i]` is the way of `openings[i]`.
    pub ways: Vec<usize>,
    /// Whether the junction was recognised rather than new.
    pub recognised: bool,
}

/// Ways within this of each other's bearing look alike to the robot (a door on a
/// corridor's line): which of them a move takes cannot be told in advance.
const TWIN_WAY_DEG: f64 = 12.0;
/// Moves tried along look-alike ways that all led one place before they count as
/// explored.
const MAX_TWIN_TRIES: u32 = 4;

impl Junction {
    /// Whether way `w` is still worth trying: fresh, or one of look-alike ways (at one
    /// bearing) that so far all led to the same junction, tried fewer than
    /// [`MAX_TWIN_TRIES`] times together: the robot cannot tell which of them it took,
    /// so it tries again rather than conclude that every way there leads back.
    pub fn is_open_way(&self, w: usize) -> bool {
        let Some(way) = self.ways.get(w) else {
            return false;
        };
        if JunctionMemory::is_fresh(way) {
            return true;
        }
        if way.blocked || way.leads_to.is_none() {
            return false;
        }
        let twins: Vec<&Way> = self
            .ways
            .iter()
            .filter(|o| {
                o.level_change == way.level_change
                    && !o.blocked
                    && match (o.bearing_deg, way.bearing_deg) {
                        (Some(a), Some(b)) => bearing_difference_deg(a, b) <= TWIN_WAY_DEG,
                        _ => false,
                    }
            })
            .collect();
        twins.len() > 1
            && twins.iter().all(|o| o.leads_to == way.leads_to)
            && twins.iter().map(|o| o.taken).sum::<u32>() < MAX_TWIN_TRIES
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct JunctionMemory {
    pub junctions: Vec<Junction>,
    #[serde(skip)]
    odometer_m: f64,
    #[serde(skip)]
    last_position: Option<[f64; 2]>,
}

fn way_matches(way: &Way, opening: &Opening) -> Option<f64> {
    if way.level_change != opening.level_change {
        return None;
    }
    match (way.bearing_deg, opening.bearing_deg) {
        (None, None) => Some(0.0),
        (Some(a), Some(b)) => {
            let d = bearing_difference_deg(a, b);
            (d <= SAME_WAY_DEG).then_some(d)
        }
        _ => None,
    }
}

impl JunctionMemory {
    /// Counts driven distance (call with every odometry reading).
    pub fn odometry(&mut self, pose: &Pose2) {
        if let Some([x, y]) = self.last_position {
            let d = pose.distance_to(x, y);
            if d.is_finite() {
                self.odometer_m += d;
            }
        }
        self.last_position = Some([pose.x_m, pose.y_m]);
    }

    pub fn get(&self, junction: usize) -> Option<&Junction> {
        self.junctions.get(junction)
    }

    /// The robot stands at a junction at `pose` seeing `openings`; it came by way `came_by`
    /// (junction, way) if it walked a corridor here, arriving with `heading_deg`;
    /// `plan_node` is the belief's confident floor-plan node, if any.
    pub fn arrive(
        &mut self,
        pose: &Pose2,
        openings: &[Opening],
        came_by: Option<(usize, usize)>,
        plan_node: Option<usize>,
    ) -> Arrival {
        self.odometry(pose);
        let found = self.recognise(pose, openings, came_by, plan_node);
        let recognised = found.is_some();
        let junction = match found {
            Some(j) => j,
            None if self.junctions.len() < MAX_JUNCTIONS => {
                self.junctions.push(Junction {
                    id: self.junctions.len(),
                    x_m: pose.x_m,
                    y_m: pose.y_m,
                    level: pose.level,
                    ways: Vec::new(),
                    visits: 0,
                    odometer_m: self.odometer_m,
                    plan_node: None,
                });
                self.junctions.len() - 1
            }
            // Memory is full: treat the robot as at the nearest remembered junction.
            None => self.nearest(pose).unwrap_or(0),
        };
        let j = &mut self.junctions[junction];
        j.visits += 1;
        j.odometer_m = self.odometer_m;
        if plan_node.is_some() {
            j.plan_node = plan_node;
        }
        let mut ways = Vec::with_capacity(openings.len());
        let mut used = vec![false; j.ways.len()];
        for o in openings {
            let best = j
                .ways
                .iter()
                .enumerate()
                .filter(|(i, _)| !used.get(*i).copied().unwrap_or(true))
                .filter_map(|(i, w)| way_matches(w, o).map(|d| (i, d)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let w = match best {
                Some((i, _)) => i,
                None => {
                    j.ways.push(Way {
                        bearing_deg: o.bearing_deg,
                        level_change: o.level_change,
                        taken: 0,
                        blocked: false,
                        blocked_on_visit: 0,
                        leads_to: None,
                        inferred: false,
                    });
                    used.push(false);
                    j.ways.len() - 1
                }
            };
            used[w] = true;
            ways.push(w);
        }
        // Link the corridor walked: the way taken leads here, and the way pointing back
        // along the arrival heading leads there.
        if let Some((from, way)) = came_by {
            let came = self
                .junctions
                .get_mut(from)
                .and_then(|j| j.ways.get_mut(way))
                .map(|w| {
                    w.leads_to = Some(junction);
                    w.inferred = false;
                    (w.bearing_deg, w.level_change)
                });
            // Driving this way showed where it leads: a sibling that was only inferred to
            // lead here (two ways at one bearing, the back link put on the other) is
            // unknown again, so it is tried rather than written off.
            if let Some(j) = self.junctions.get_mut(from) {
                for (i, w) in j.ways.iter_mut().enumerate() {
                    if i != way && w.inferred && w.leads_to == Some(junction) {
                        w.leads_to = None;
                        w.inferred = false;
                    }
                }
            }
            let j = &mut self.junctions[junction];
            let back_way = match came {
                // A lift or stairs: the way back is the shaft going the other way.
                Some((None, change)) => ways.iter().copied().find(|&w| {
                    j.ways[w].bearing_deg.is_none() && j.ways[w].level_change == -change
                }),
                // A corridor: the way pointing back along the arrival heading.
                Some((Some(_), _)) => {
                    let back = crate::geometry::wrap_deg(pose.heading_rad.to_degrees() + 180.0);
                    ways.iter()
                        .copied()
                        .filter_map(|w| {
                            j.ways[w]
                                .bearing_deg
                                .map(|b| (w, bearing_difference_deg(b, back)))
                        })
                        .filter(|(_, d)| *d <= 50.0)
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map(|(w, _)| w)
                }
                None => None,
            };
            // A way already driven to `from` is the way back: no need to guess one.
            let known_back = j
                .ways
                .iter()
                .any(|w| w.leads_to == Some(from) && !w.inferred);
            if let Some(w) = back_way.filter(|_| !known_back) {
                if from != junction && j.ways[w].leads_to.is_none() {
                    j.ways[w].leads_to = Some(from);
                    j.ways[w].inferred = true;
                }
            }
        }
        Arrival {
            junction,
            ways,
            recognised,
        }
    }

    fn nearest(&self, pose: &Pose2) -> Option<usize> {
        self.junctions
            .iter()
            .filter(|j| j.level == pose.level)
            .min_by(|a, b| {
                pose.distance_to(a.x_m, a.y_m)
                    .total_cmp(&pose.distance_to(b.x_m, b.y_m))
            })
            .map(|j| j.id)
    }

    /// A remembered junction this is: the belief's node when confident and seen before;
    /// else the nearest within the drift tolerance whose ways match what is seen now.
    fn recognise(
        &self,
        pose: &Pose2,
        openings: &[Opening],
        came_by: Option<(usize, usize)>,
        plan_node: Option<usize>,
    ) -> Option<usize> {
        if let Some(node) = plan_node {
            if let Some(j) = self
                .junctions
                .iter()
                .find(|j| j.plan_node == Some(node) && j.level == pose.level)
            {
                return Some(j.id);
            }
        }
        let from = came_by.map(|(j, _)| j);
        self.junctions
            .iter()
            .filter(|j| j.level == pose.level && Some(j.id) != from)
            // The belief says this is another floor-plan node: not the same junction.
            .filter(|j| !(plan_node.is_some() && j.plan_node.is_some() && j.plan_node != plan_node))
            .filter_map(|j| {
                let driven = (self.odometer_m - j.odometer_m).max(0.0);
                let tolerance = (BASE_TOLERANCE_M + DRIFT_SHARE * driven).min(MAX_TOLERANCE_M);
                let d = pose.distance_to(j.x_m, j.y_m);
                if d > tolerance {
                    return None;
                }
                let matched = openings
                    .iter()
                    .filter(|o| j.ways.iter().any(|w| way_matches(w, o).is_some()))
                    .count();
                // Openings can be missed or invented: allow one mismatch either way.
                let enough = matched + 1 >= openings.len().min(j.ways.len()).max(1);
                enough.then_some((j.id, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    pub fn mark_taken(&mut self, junction: usize, way: usize) {
        if let Some(w) = self
            .junctions
            .get_mut(junction)
            .and_then(|j| j.ways.get_mut(way))
        {
            w.taken = w.taken.saturating_add(1);
        }
    }

    pub fn mark_blocked(&mut self, junction: usize, way: usize) {
        if let Some(j) = self.junctions.get_mut(junction) {
            let visits = j.visits;
            if let Some(w) = j.ways.get_mut(way) {
                w.blocked = true;
                w.blocked_on_visit = visits;
            }
        }
    }

    /// A blocked way walked to its end after all (it was a look that went wrong, or a
    /// door opened again).
    pub fn mark_unblocked(&mut self, junction: usize, way: usize) {
        if let Some(w) = self
            .junctions
            .get_mut(junction)
            .and_then(|j| j.ways.get_mut(way))
        {
            w.blocked = false;
        }
    }

    /// Whether a blocked way may be tried once more: on a later visit than the one that
    /// found it blocked (a new look at the junction), and only if it was set off along
    /// once. Meant for a plan the robot is sure of that wants that way: a recess or a
    /// misread opening at the way's bearing blocks it in memory, not in the building.
    pub fn may_retry_blocked(&self, junction: usize, way: usize) -> bool {
        self.junctions.get(junction).is_some_and(|j| {
            j.ways
                .get(way)
                .is_some_and(|w| w.blocked && w.taken < 2 && j.visits > w.blocked_on_visit)
        })
    }

    /// Whether a way is still unexplored: never taken, not blocked, not known to lead
    /// somewhere already.
    pub fn is_fresh(way: &Way) -> bool {
        way.taken == 0 && !way.blocked && way.leads_to.is_none()
    }

    /// The way to take at `from` on the shortest known route (over ways that lead to
    /// known junctions) to another junction that still has a fresh way, preferring
    /// junctions that `prefer` accepts.
    pub fn way_to_frontier(
        &self,
        from: usize,
        prefer: impl Fn(&Junction) -> bool,
    ) -> Option<usize> {
        self.way_to_frontier_where(from, &prefer)
            .or_else(|| self.way_to_frontier_where(from, &|_| true))
    }

    fn way_to_frontier_where(
        &self,
        from: usize,
        accept: &dyn Fn(&Junction) -> bool,
    ) -> Option<usize> {
        use std::cmp::Reverse;
        let n = self.junctions.len();
        if from >= n {
            return None;
        }
        let mut dist = vec![f64::INFINITY; n];
        let mut first: Vec<Option<usize>> = vec![None; n];
        let mut heap = std::collections::BinaryHeap::new();
        dist[from] = 0.0;
        heap.push((Reverse(Cost(0.0)), from));
        while let Some((Reverse(Cost(d)), j)) = heap.pop() {
            if d > dist[j] {
                continue;
            }
            let junction = &self.junctions[j];
            if j != from
                && accept(junction)
                && (0..junction.ways.len()).any(|w| junction.is_open_way(w))
            {
                return first[j];
            }
            for (w, way) in junction.ways.iter().enumerate() {
                let Some(to) = way.leads_to.filter(|_| !way.blocked) else {
                    continue;
                };
                let Some(target) = self.junctions.get(to) else {
                    continue;
                };
                let step = (junction.x_m - target.x_m)
                    .hypot(junction.y_m - target.y_m)
                    .max(0.1);
                let nd = d + step;
                if nd < dist[to] {
                    dist[to] = nd;
                    first[to] = if j == from { Some(w) } else { first[j] };
                    heap.push((Reverse(Cost(nd)), to));
                }
            }
        }
        None
    }
}

#[derive(Clone, Copy, PartialEq)]
struct Cost(f64);
impl Eq for Cost {}
impl PartialOrd for Cost {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cost {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests;
