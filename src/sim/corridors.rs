//! The floor plan's walkable space as a laser sees it: every walkable corridor of the
//! route graph is a strip `corridor_width_m` wide along its polyline (squared off half a
//! width past each end, so strips meeting at a junction leave no notch), and the free
//! space is their union, cut by the walls the plan draws. `ray_cast` gives the scan a
//! robot standing there would measure; the simulator reads its openings from it, and
//! `sim-robot` publishes it as `/scan`.
//!
//! Floor plans in docs/FORMATS.md carry a route graph, not wall outlines, so the walls here
//! are implied by the corridors. A ray leaves the union where no strip contains it any
//! more: it is followed from strip to strip (each strip is convex, so its exit along a
//! ray is exact), never marched in steps.

use crate::floorplan::FloorPlan;

/// One straight corridor strip: points `origin + s u + t n` with `0 <= s <= length_m` and
/// `|t| <= half_width_m`.
#[derive(Clone, Debug)]
struct Strip {
    origin: [f64; 2],
    along: [f64; 2],
    across: [f64; 2],
    length_m: f64,
    half_width_m: f64,
}

/// Points on a strip's boundary count as inside by this much, so a ray leaving one strip
/// where it enters the next does not stop in the seam.
const SEAM_M: f64 = 1e-6;

impl Strip {
    fn local(&self, p: [f64; 2]) -> (f64, f64) {
        let d = [p[0] - self.origin[0], p[1] - self.origin[1]];
        (
            d[0] * self.along[0] + d[1] * self.along[1],
            d[0] * self.across[0] + d[1] * self.across[1],
        )
    }

    fn contains(&self, p: [f64; 2]) -> bool {
        let (s, t) = self.local(p);
        (-SEAM_M..=self.length_m + SEAM_M).contains(&s) && t.abs() <= self.half_width_m + SEAM_M
    }

    /// How far a ray from `p` (inside) along the unit `dir` runs before it leaves.
    fn exit_m(&self, p: [f64; 2], dir: [f64; 2]) -> f64 {
        let (s, t) = self.local(p);
        let ds = dir[0] * self.along[0] + dir[1] * self.along[1];
        let dt = dir[0] * self.across[0] + dir[1] * self.across[1];
        let slab = |x: f64, dx: f64, lo: f64, hi: f64| {
            if dx > 1e-12 {
                (hi - x) / dx
            } else if dx < -1e-12 {
                (lo - x) / dx
            } else {
                f64::INFINITY
            }
        };
        slab(s, ds, 0.0, self.length_m)
            .min(slab(t, dt, -self.half_width_m, self.half_width_m))
            .max(0.0)
    }

    fn bounds(&self) -> [f64; 4] {
        let corners = [(0.0, -1.0), (0.0, 1.0), (1.0, -1.0), (1.0, 1.0)].map(|(a, b)| {
            [
                self.origin[0]
                    + a * self.length_m * self.along[0]
                    + b * self.half_width_m * self.across[0],
                self.origin[1]
                    + a * self.length_m * self.along[1]
                    + b * self.half_width_m * self.across[1],
            ]
        });
        let mut out = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for c in corners {
            out[0] = out[0].min(c[0]);
            out[1] = out[1].min(c[1]);
            out[2] = out[2].max(c[0]);
            out[3] = out[3].max(c[1]);
        }
        out
    }
}

/// Strips are found through a grid of cells this size.
const CELL_M: f64 = 4.0;
/// A ray crosses at most this many strips before it is taken to have left the building
/// (bounded work whatever the plan).
const MAX_STRIPS_PER_RAY: usize = 256;
/// Grid cells per level at most (a plan spread over a continent gets coarser cells).
const MAX_CELLS: usize = 1 << 20;

#[derive(Clone, Debug, Default)]
struct LevelSpace {
    strips: Vec<Strip>,
    walls: Vec<[[f64; 2]; 2]>,
    min: [f64; 2],
    cell_m: f64,
    columns: usize,
    rows: usize,
    /// Strip indices overlapping each cell, row-major.
    cells: Vec<Vec<usize>>,
}

impl LevelSpace {
    fn index(&mut self) {
        if self.strips.is_empty() {
            return;
        }
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for s in &self.strips {
            let sb = s.bounds();
            b = [
                b[0].min(sb[0]),
                b[1].min(sb[1]),
                b[2].max(sb[2]),
                b[3].max(sb[3]),
            ];
        }
        let (w, h) = ((b[2] - b[0]).max(1.0), (b[3] - b[1]).max(1.0));
        let mut cell = CELL_M;
        while (w / cell).ceil() * (h / cell).ceil() > MAX_CELLS as f64 {
            cell *= 2.0;
        }
        self.min = [b[0], b[1]];
        self.cell_m = cell;
        self.columns = (w / cell).ceil() as usize + 1;
        self.rows = (h / cell).ceil() as usize + 1;
        self.cells = vec![Vec::new(); self.columns * self.rows];
        for (i, s) in self.strips.iter().enumerate() {
            let sb = s.bounds();
            let (c0, r0) = self.cell_of([sb[0], sb[1]]).unwrap_or((0, 0));
            let (c1, r1) = self
                .cell_of([sb[2], sb[3]])
                .unwrap_or((self.columns - 1, self.rows - 1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    self.cells[r * self.columns + c].push(i);
                }
            }
        }
    }

    fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = ((p[0] - self.min[0]) / self.cell_m).floor();
        let r = ((p[1] - self.min[1]) / self.cell_m).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.columns && (r as usize) < self.rows)
            .then_some((c as usize, r as usize))
    }

    fn strips_at(&self, p: [f64; 2]) -> impl Iterator<Item = &Strip> {
        let cell = self
            .cell_of(p)
            .map(|(c, r)| self.cells[r * self.columns + c].as_slice())
            .unwrap_or(&[]);
        cell.iter()
            .map(|&i| &self.strips[i])
            .filter(move |s| s.contains(p))
    }

    /// Distance from `p` along the unit `dir` to where the free space ends (0 when `p`
    /// is not in it), at most `max_m` (then infinity).
    fn free_run_m(&self, p: [f64; 2], dir: [f64; 2], max_m: f64) -> f64 {
        let mut t = 0.0;
        for _ in 0..MAX_STRIPS_PER_RAY {
            let q = [p[0] + t * dir[0], p[1] + t * dir[1]];
            let next = self
                .strips_at(q)
                .map(|s| t + s.exit_m(q, dir))
                .fold(t, f64::max);
            if next <= t + 1e-9 || next > max_m {
                return if next > max_m { f64::INFINITY } else { t };
            }
            t = next;
        }
        t
    }
}

/// The walkable space of every level of a floor plan.
#[derive(Clone, Debug)]
pub struct CorridorSpace {
    levels: std::collections::BTreeMap<i64, LevelSpace>,
}

/// Corridors are this wide when the plan says nothing else.
pub const DEFAULT_CORRIDOR_WIDTH_M: f64 = 2.0;

impl CorridorSpace {
    pub fn from_plan(plan: &FloorPlan, corridor_width_m: f64) -> Self {
        let half = (corridor_width_m / 2.0).clamp(0.1, 50.0);
        let mut levels: std::collections::BTreeMap<i64, LevelSpace> = Default::default();
        for (e, edge) in plan.edges.iter().enumerate() {
            if !edge.walkable {
                continue;
            }
            let (a, b) = (
                &plan.nodes[plan.edge_start(e)],
                &plan.nodes[plan.edge_end(e)],
            );
            if a.level != b.level {
                continue; // a lift or stairs: no corridor on either floor
            }
            let space = levels.entry(a.level).or_default();
            for pair in edge.points.windows(2) {
                let (p, q) = (pair[0], pair[1]);
                let length = (q[0] - p[0]).hypot(q[1] - p[1]);
                if !length.is_finite() || length < 1e-6 {
                    continue;
                }
                let along = [(q[0] - p[0]) / length, (q[1] - p[1]) / length];
                space.strips.push(Strip {
                    origin: [p[0] - half * along[0], p[1] - half * along[1]],
                    along,
                    across: [-along[1], along[0]],
                    length_m: length + 2.0 * half,
                    half_width_m: half,
                });
            }
        }
        for wall in &plan.walls {
            if let Some(space) = levels.get_mut(&wall.level) {
                space
                    .walls
                    .extend(wall.points.windows(2).map(|w| [w[0], w[1]]));
            }
        }
        for space in levels.values_mut() {
            space.index();
        }
        CorridorSpace { levels }
    }

    /// Adds a wall segment on `level` (a door shut across a corridor): scans stop at it.
    pub fn add_wall(&mut self, level: i64, segment_m: [[f64; 2]; 2]) {
        if let Some(space) = self.levels.get_mut(&level) {
            space.walls.push(segment_m);
        }
    }

    /// Whether `(x_m, y_m)` on `level` is in a corridor.
    pub fn is_free(&self, level: i64, x_m: f64, y_m: f64) -> bool {
        self.levels
            .get(&level)
            .is_some_and(|s| s.strips_at([x_m, y_m]).next().is_some())
    }

    /// Whether the straight line from `from` to `to` on `level` stays in the corridors
    /// and crosses no drawn wall, up to `slack_m` short of `to` (a plate on a corridor's
    /// wall sits where the free space ends).
    pub fn clear_line(&self, level: i64, from: [f64; 2], to: [f64; 2], slack_m: f64) -> bool {
        let Some(space) = self.levels.get(&level) else {
            return false;
        };
        let length = (to[0] - from[0]).hypot(to[1] - from[1]);
        if !length.is_finite() || length <= slack_m {
            return length.is_finite();
        }
        let dir = [(to[0] - from[0]) / length, (to[1] - from[1]) / length];
        let reach = length - slack_m.max(0.0);
        let free = space.free_run_m(from, dir, reach);
        let walled = space
            .walls
            .iter()
            .filter_map(|[p, q]| crate::geometry::ray_segment(from[0], from[1], dir, *p, *q))
            .any(|hit| hit < reach);
        free >= reach && !walled
    }

    /// A scan from `(x_m, y_m)` on `level` facing `heading_rad`: `rays` rays over the full
    /// circle starting straight behind (the layout of `perception::scan::ray_cast_scan`),
    /// each the distance to the end of the free space or to a drawn wall, whichever is
    /// nearer; beyond `max_range_m` as infinity.
    pub fn ray_cast(
        &self,
        level: i64,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
        rays: usize,
        max_range_m: f64,
    ) -> Vec<f32> {
        let rays = rays.clamp(3, 100_000);
        let Some(space) = self.levels.get(&level) else {
            return vec![0.0; rays];
        };
        (0..rays)
            .map(|i| {
                let a = crate::perception::scan::full_circle_ray_rad(heading_rad, i, rays);
                let dir = [a.cos(), a.sin()];
                let free = space.free_run_m([x_m, y_m], dir, max_range_m);
                let wall = space
                    .walls
                    .iter()
                    .filter_map(|[p, q]| crate::geometry::ray_segment(x_m, y_m, dir, *p, *q))
                    .fold(f64::INFINITY, f64::min);
                let hit = free.min(wall);
                if hit > max_range_m {
                    f32::INFINITY
                } else {
                    hit as f32
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::scan::{read_scan, Scan, ScanSettings};

    fn plan(json: &str) -> FloorPlan {
        crate::floorplan::parse_floor_plan(json, "test").unwrap()
    }

    /// A plus-shaped junction at the origin with arms 10 m long.
    fn cross() -> FloorPlan {
        let node = |id: i64, x: f64, y: f64| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id},"metadata":{{"level":0}}}},"geometry":{{"type":"Point","coordinates":[{x},{y}]}}}}"#
            )
        };
        let edge = |id: i64, a: i64, b: i64, pts: &str| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id},"startid":{a},"endid":{b}}},"geometry":{{"type":"MultiLineString","coordinates":[[{pts}]]}}}}"#
            )
        };
        let features = [
            node(1, 0.0, 0.0),
            node(2, 10.0, 0.0),
            node(3, -10.0, 0.0),
            node(4, 0.0, 10.0),
            node(5, 0.0, -10.0),
            edge(11, 1, 2, "[0,0],[10,0]"),
            edge(12, 1, 3, "[0,0],[-10,0]"),
            edge(13, 1, 4, "[0,0],[0,10]"),
            edge(14, 1, 5, "[0,0],[0,-10]"),
        ];
        plan(&format!(
            r#"{{"type":"FeatureCollection","features":[{}]}}"#,
            features.join(",")
        ))
    }

    #[test]
    fn a_scan_at_a_cross_shows_four_ways_and_walls_two_metres_apart() {
        let space = CorridorSpace::from_plan(&cross(), 2.0);
        let ranges = space.ray_cast(0, 0.0, 0.0, 0.0, 720, 20.0);
        let scan = Scan::all_round(&ranges, 20.0);
        let read = read_scan(&scan, &ScanSettings::default());
        assert!(read.at_junction);
        let bearings: Vec<f64> = read.openings.iter().map(|o| o.bearing_deg).collect();
        assert_eq!(bearings.len(), 4, "{read:?}");
        for want in [-180.0, -90.0, 0.0, 90.0] {
            let near = |b: &f64| crate::geometry::wrap_deg(b - want).abs() < 3.0;
            assert!(bearings.iter().any(near), "{want}: {bearings:?}");
        }
        for o in &read.openings {
            assert!((o.width_m - 2.0).abs() < 0.2, "{read:?}");
        }
        // Along an arm, the corridor is 2 m wide and ends 1 m past the last node.
        let side = space.ray_cast(0, 5.0, 0.0, 0.0, 4, 20.0);
        // Rays: behind, right, ahead, left.
        assert!(
            (side[1] - 1.0).abs() < 1e-4 && (side[3] - 1.0).abs() < 1e-4,
            "{side:?}"
        );
        assert!((side[2] - 6.0).abs() < 1e-4, "{side:?}");
        assert!((side[0] - 16.0).abs() < 1e-4, "{side:?}");
    }

    #[test]
    fn rays_beyond_range_are_infinite_and_outside_the_space_are_zero() {
        let space = CorridorSpace::from_plan(&cross(), 2.0);
        let far = space.ray_cast(0, 0.0, 0.0, 0.0, 4, 5.0);
        assert!(far.iter().all(|r| r.is_infinite()), "{far:?}");
        let outside = space.ray_cast(0, 5.0, 5.0, 0.0, 8, 20.0);
        assert!(outside.iter().all(|&r| r == 0.0), "{outside:?}");
        assert!(!space.is_free(0, 5.0, 5.0) && space.is_free(0, 5.0, 0.5));
        assert!(space
            .ray_cast(3, 0.0, 0.0, 0.0, 8, 20.0)
            .iter()
            .all(|&r| r == 0.0));
    }
}
