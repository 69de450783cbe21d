//! The route nodes bucketed in a square grid per level, so "the nearest route node to a
//! point" (a sign's anchor, a pose snapped to the plan) costs the nodes of a few cells
//! instead of every node of the building: loading a 5,000-junction building with 13,000
//! boards anchored each board by scanning all 7,500 nodes.
//!
//! Answers are exactly those of the full scan, ties by node id included: rings of cells
//! are searched outward until no unsearched cell can hold a node as near as the best.

use std::collections::HashMap;

/// Side of a grid cell, metres: a few corridors' widths, so a ring holds a few nodes.
const CELL_M: f64 = 8.0;

#[derive(Clone, Debug, Default)]
pub(crate) struct RouteGrid {
    /// `(level, cell x, cell y)` -> route node indices.
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
    /// Per level, the cell bounds `[min x, min y, max x, max y]` (where rings stop).
    bounds: HashMap<i64, [i64; 4]>,
}

fn cell_of(x_m: f64, y_m: f64) -> (i64, i64) {
    // Saturating casts: a coordinate of 1e300 lands in the last cell, not UB.
    ((x_m / CELL_M).floor() as i64, (y_m / CELL_M).floor() as i64)
}

impl RouteGrid {
    /// The grid of `points` (node index, x, y, level).
    pub(crate) fn new(points: impl Iterator<Item = (usize, f64, f64, i64)>) -> Self {
        let mut grid = RouteGrid::default();
        for (n, x, y, level) in points {
            let (cx, cy) = cell_of(x, y);
            grid.cells.entry((level, cx, cy)).or_default().push(n);
            let b = grid.bounds.entry(level).or_insert([cx, cy, cx, cy]);
            *b = [b[0].min(cx), b[1].min(cy), b[2].max(cx), b[3].max(cy)];
        }
        grid
    }

    /// The node of least `(distance, tie)` on `level` (`distance_of` gives a node's
    /// distance to the query point, `tie` its tie-break key), or `None` on an empty level.
    pub(crate) fn nearest(
        &self,
        x_m: f64,
        y_m: f64,
        level: i64,
        distance_of: impl Fn(usize) -> f64,
        tie: impl Fn(usize) -> i64,
    ) -> Option<usize> {
        let bounds = self.bounds.get(&level)?;
        let (qx, qy) = cell_of(x_m, y_m);
        // Rings beyond this one hold no cell of the level.
        let last_ring = [
            qx.saturating_sub(bounds[0]),
            bounds[2].saturating_sub(qx),
            qy.saturating_sub(bounds[1]),
            bounds[3].saturating_sub(qy),
        ]
        .into_iter()
        .max()
        .unwrap_or(0)
        .max(0);
        let mut best: Option<(f64, i64, usize)> = None;
        let mut ring: i64 = 0;
        loop {
            for (cx, cy) in ring_cells(qx, qy, ring) {
                for &n in self.cells.get(&(level, cx, cy)).into_iter().flatten() {
                    let key = (distance_of(n), tie(n));
                    let better = best.is_none_or(|(d, t, _)| {
                        key.0.total_cmp(&d).then(key.1.cmp(&t)) == std::cmp::Ordering::Less
                    });
                    if better {
                        best = Some((key.0, key.1, n));
                    }
                }
            }
            // Every node in ring `ring + 1` or beyond is at least `ring` cells away.
            let done = best.is_some_and(|(d, _, _)| d < ring as f64 * CELL_M);
            if done || ring >= last_ring {
                return best.map(|(_, _, n)| n);
            }
            ring += 1;
        }
    }
}

/// The cells at Chebyshev distance `ring` from `(qx, qy)`.
fn ring_cells(qx: i64, qy: i64, ring: i64) -> Vec<(i64, i64)> {
    if ring == 0 {
        return vec![(qx, qy)];
    }
    let mut cells = Vec::with_capacity(8 * ring as usize);
    for d in -ring..=ring {
        cells.push((qx + d, qy - ring));
        cells.push((qx + d, qy + ring));
    }
    for d in (-ring + 1)..ring {
        cells.push((qx - ring, qy + d));
        cells.push((qx + ring, qy + d));
    }
    cells
}

impl super::FloorPlan {
    /// Nearest route node on `level` to a point, ties broken by node id.
    pub fn nearest_route_node(&self, x_m: f64, y_m: f64, level: i64) -> Option<usize> {
        self.route_grid.nearest(
            x_m,
            y_m,
            level,
            |n| (self.nodes[n].x_m - x_m).hypot(self.nodes[n].y_m - y_m),
            |n| self.nodes[n].id,
        )
    }

    /// The route node nearest `node` on its level other than itself (ties by id).
    pub fn nearest_other_route_node(&self, node: usize) -> Option<usize> {
        let at = &self.nodes[node];
        let found = self.route_grid.nearest(
            at.x_m,
            at.y_m,
            at.level,
            |n| {
                if n == node {
                    f64::INFINITY
                } else {
                    (self.nodes[n].x_m - at.x_m).hypot(self.nodes[n].y_m - at.y_m)
                }
            },
            |n| self.nodes[n].id,
        )?;
        (found != node).then_some(found)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The grid's nearest node is the full scan's, ties by id included.
        #[test]
        fn the_grid_answers_as_the_full_scan(
            points in proptest::collection::vec((-200.0f64..200.0, -200.0f64..200.0, 0i64..2), 1..80),
            queries in proptest::collection::vec((-300.0f64..300.0, -300.0f64..300.0, 0i64..3), 1..20),
        ) {
            // Coordinates on a 0.5 m lattice, so equal distances (ties) happen.
            let points: Vec<(f64, f64, i64)> = points
                .into_iter()
                .map(|(x, y, l)| ((x * 2.0).round() / 2.0, (y * 2.0).round() / 2.0, l))
                .collect();
            let grid = RouteGrid::new(points.iter().enumerate().map(|(i, p)| (i, p.0, p.1, p.2)));
            for (x, y, level) in queries {
                let d = |n: usize| (points[n].0 - x).hypot(points[n].1 - y);
                let tie = |n: usize| (n as i64 * 7919) % 101;
                let scan = (0..points.len())
                    .filter(|&n| points[n].2 == level)
                    .min_by(|&a, &b| d(a).total_cmp(&d(b)).then(tie(a).cmp(&tie(b))));
                prop_assert_eq!(grid.nearest(x, y, level, d, tie), scan);
            }
        }
    }
}
