//! Corridors from a 2D laser scan (`sensor_msgs/LaserScan`, the scan every Nav2 robot
//! has): whether the robot stands at a junction, and the bearings and widths of the ways
//! leaving it. This is how a robot senses what the simulator's `Opening`s stand for.
//!
//! A way out is a run of rays that reach far (past `open_range_m`); its mouth is bounded
//! by the wall points just outside the run, whose distance apart is the way's width and
//! whose midpoint gives its bearing. Runs split by something small (a person, a bin:
//! narrower than `clutter_max_m` where it stands) are one way. A junction is anything but
//! a plain corridor: not exactly two ways, or two that are not roughly opposite. A very
//! wide run (an atrium, an open hall) is reported as ways every `open_area_step_deg`
//! across it, since a robot can leave an open area in any of those directions.
//!
//! Its unit tests (T, X, L junctions, dead ends, atriums, doors, clutter) are in
//! `scan/tests.rs`.

use serde::Serialize;

#[derive(Clone, Debug, PartialEq)]
pub struct ScanSettings {
    /// A ray at least this long looks down a way out.
    pub open_range_m: f64,
    /// Narrower mouths are not ways (a gap between a wall and a pillar).
    pub min_width_m: f64,
    /// A blocked run of rays this narrow (where it stands) is clutter inside a way.
    pub clutter_max_m: f64,
    /// Runs wider than this are an open area...
    pub open_area_deg: f64,
    /// ...and reported as ways this far apart.
    pub open_area_step_deg: f64,
    /// Two ways within this of opposite make a corridor, not a junction.
    pub corridor_tolerance_deg: f64,
    /// Ways (or runs across clutter) closer than this are one way.
    pub same_way_deg: f64,
}

impl Default for ScanSettings {
    fn default() -> Self {
        ScanSettings {
            open_range_m: 3.0,
            min_width_m: 0.7,
            clutter_max_m: 0.8,
            open_area_deg: 150.0,
            open_area_step_deg: 90.0,
            corridor_tolerance_deg: 30.0,
            same_way_deg: 30.0,
        }
    }
}

/// A way out seen in a scan, in the scan's frame (degrees counter-clockwise from x).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanOpening {
    pub bearing_deg: f64,
    pub width_m: f64,
    /// The mouth's midpoint in the scan's frame, metres (where the way begins: a robot
    /// following a corridor stops abeam of a side way's mouth).
    pub mouth_m: [f64; 2],
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanReading {
    pub at_junction: bool,
    pub openings: Vec<ScanOpening>,
}

/// A scan: `ranges_m[i]` along `angle_min_rad + i * angle_increment_rad`. Invalid rays
/// (NaN, zero, below `range_min_m`) count as short; rays past `range_max_m` or infinite
/// as long, as the LaserScan convention has it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan<'a> {
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    pub ranges_m: &'a [f32],
}

/// Angle of ray `i` of `rays` in a full-circle scan starting straight behind a robot
/// heading `heading_rad`: the layout `ray_cast_scan`, the simulator's corridors and
/// [`Scan::all_round`] share.
pub fn full_circle_ray_rad(heading_rad: f64, i: usize, rays: usize) -> f64 {
    heading_rad - std::f64::consts::PI + i as f64 * std::f64::consts::TAU / rays.max(1) as f64
}

impl<'a> Scan<'a> {
    /// A scan laid out as [`full_circle_ray_rad`] lays rays (from straight behind, over
    /// the full circle, in the robot's frame), valid from 5 cm to `range_max_m`.
    pub fn all_round(ranges_m: &'a [f32], range_max_m: f64) -> Scan<'a> {
        Scan {
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: std::f64::consts::TAU / ranges_m.len().max(1) as f64,
            range_min_m: 0.05,
            range_max_m,
            ranges_m,
        }
    }
}

impl Scan<'_> {
    pub(crate) fn angle(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_increment_rad
    }

    /// Range of ray `i`: long rays as `range_max_m`, invalid ones as 0.
    pub(crate) fn range(&self, i: usize) -> f64 {
        let r = f64::from(self.ranges_m[i]);
        if r.is_infinite() && r > 0.0 {
            return self.range_max_m;
        }
        if !r.is_finite() || r < self.range_min_m.max(0.0) {
            return 0.0;
        }
        r.min(self.range_max_m)
    }

    fn point(&self, i: usize) -> [f64; 2] {
        let (a, r) = (self.angle(i), self.range(i));
        [r * a.cos(), r * a.sin()]
    }

    /// Whether the rays cover the full circle (so runs wrap around).
    fn full_circle(&self) -> bool {
        let span = self.angle_increment_rad.abs() * self.ranges_m.len() as f64;
        span >= std::f64::consts::TAU - 1.5 * self.angle_increment_rad.abs()
    }
}

/// Reads the ways out of one scan. Scans with no rays, a bad increment or limits that
/// are not finite give nothing.
pub fn read_scan(scan: &Scan<'_>, settings: &ScanSettings) -> ScanReading {
    let n = scan.ranges_m.len();
    let step_ok = scan.angle_increment_rad.is_finite() && scan.angle_increment_rad.abs() > 1e-6;
    let limits_ok = scan.angle_min_rad.is_finite()
        && scan.range_max_m.is_finite()
        && scan.range_max_m > 0.0
        && !scan.range_min_m.is_nan();
    if n < 3 || !step_ok || !limits_ok || n > 100_000 {
        return ScanReading {
            at_junction: false,
            openings: Vec::new(),
        };
    }
    let filled = fill_dropouts(scan);
    let scan = &Scan {
        ranges_m: &filled,
        ..*scan
    };
    let open: Vec<bool> = (0..n)
        .map(|i| scan.range(i) >= settings.open_range_m)
        .collect();
    let mut runs = open_runs(&open, scan.full_circle());
    // Valleys first: the dip clutter makes is its own gap of closed rays, and a merge
    // across it must not be split again.
    split_at_valleys(scan, &mut runs);
    merge_across_clutter(scan, &mut runs, &open, settings);
    let step_deg = scan.angle_increment_rad.abs().to_degrees();
    let mut openings = Vec::new();
    for &(start, len) in &runs {
        let span_deg = len as f64 * step_deg;
        if len >= n {
            // Open all round: an open area with no walls in range.
            openings.extend(spread(scan, start, len, settings));
            continue;
        }
        let before = (start + n - 1) % n;
        let after = (start + len) % n;
        let (a, b) = (scan.point(before), scan.point(after));
        let width_m = (a[0] - b[0]).hypot(a[1] - b[1]);
        if span_deg > settings.open_area_deg {
            openings.extend(spread(scan, start, len, settings));
        } else if width_m >= settings.min_width_m {
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            // The mouth's midpoint is the way's direction, unless the robot stands in
            // the mouth itself; then the run's middle ray is.
            let bearing_deg = if mid[0].hypot(mid[1]) > 0.3 {
                mid[1].atan2(mid[0]).to_degrees()
            } else {
                scan.angle((start + len / 2) % n).to_degrees()
            };
            openings.push(ScanOpening {
                bearing_deg: crate::geometry::wrap_deg(bearing_deg),
                width_m,
                mouth_m: mid,
            });
        }
    }
    openings.sort_by(|a, b| a.bearing_deg.total_cmp(&b.bearing_deg));
    join_close_ways(&mut openings, settings);
    let at_junction = match openings.as_slice() {
        [a, b] => {
            let d = crate::geometry::bearing_difference_deg(a.bearing_deg, b.bearing_deg);
            d < 180.0 - settings.corridor_tolerance_deg
        }
        _ => true,
    };
    ScanReading {
        at_junction,
        openings,
    }
}

/// Gaps of invalid rays up to this long are dropouts, filled from their neighbours.
const MAX_DROPOUT_RAYS: usize = 4;

/// The ranges with short gaps of invalid rays (NaN, or below `range_min_m`: dark or
/// shiny surfaces return nothing now and then) filled with the longer of the valid rays
/// either side, so a dropout inside a corridor's mouth does not cut the way in two.
/// Longer gaps stay invalid (a glass wall is not a way out).
fn fill_dropouts(scan: &Scan<'_>) -> Vec<f32> {
    let ranges = scan.ranges_m;
    let n = ranges.len();
    let range_min = scan.range_min_m.max(0.0);
    let valid =
        |r: f32| r > 0.0 && (r.is_infinite() || (r.is_finite() && f64::from(r) >= range_min));
    let mut out = ranges.to_vec();
    let Some(first_valid) = ranges.iter().position(|&r| valid(r)) else {
        return out;
    };
    // Walk from a valid ray, so on a full circle no gap straddles the walk's start.
    let wraps = scan.full_circle();
    let origin = if wraps { first_valid } else { 0 };
    let idx = |k: usize| (origin + k) % n;
    let mut k = 0;
    while k < n {
        if valid(ranges[idx(k)]) {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && !valid(ranges[idx(k)]) {
            k += 1;
        }
        let before = (start > 0).then(|| ranges[idx(start - 1)]);
        let after = if k < n {
            Some(ranges[idx(k)])
        } else {
            wraps.then(|| ranges[idx(0)])
        };
        if k - start <= MAX_DROPOUT_RAYS {
            if let (Some(a), Some(b)) = (before, after) {
                for j in start..k {
                    out[idx(j)] = a.max(b);
                }
            }
        }
    }
    out
}

/// Runs of open rays as (first index, length); with a full circle a run may wrap.
fn open_runs(open: &[bool], wraps: bool) -> Vec<(usize, usize)> {
    let n = open.len();
    if open.iter().all(|&o| o) {
        return vec![(0, n)];
    }
    // Start scanning just after a closed ray so a wrapping run is found whole.
    let origin = if wraps {
        open.iter().position(|&o| !o).map_or(0, |i| (i + 1) % n)
    } else {
        0
    };
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        let idx = (origin + i) % n;
        if open[idx] {
            let start = idx;
            let mut len = 0;
            while i < n && open[(origin + i) % n] {
                len += 1;
                i += 1;
            }
            if !wraps && start + len > n {
                len = n - start;
            }
            runs.push((start, len));
        } else {
            i += 1;
        }
    }
    runs
}

/// Joins runs separated by a narrow obstacle (narrower than `clutter_max_m` where it
/// stands, and not a wall: the runs on both sides stay open beyond it).
fn merge_across_clutter(
    scan: &Scan<'_>,
    runs: &mut Vec<(usize, usize)>,
    open: &[bool],
    settings: &ScanSettings,
) {
    let n = open.len();
    let wraps = scan.full_circle();
    let mut merged: Vec<(usize, usize)> = Vec::new();
    let count = runs.len();
    if count < 2 {
        return;
    }
    let mut used = vec![false; count];
    for k in 0..count {
        if used[k] {
            continue;
        }
        let (start, mut len) = runs[k];
        used[k] = true;
        let mut next = k + 1;
        loop {
            let candidate = if next < count {
                Some(next)
            } else if wraps && !used[0] && next % count == 0 {
                Some(0)
            } else {
                None
            };
            let Some(j) = candidate.filter(|&j| !used[j]) else {
                break;
            };
            let end = (start + len) % n;
            let gap = (runs[j].0 + n - end) % n;
            if gap == 0 || gap > n / 4 {
                break;
            }
            // The obstacle's extent: from its first to its last ray, at its distance.
            let first = scan.point(end);
            let last = scan.point((end + gap - 1) % n);
            let extent = (first[0] - last[0]).hypot(first[1] - last[1]);
            let nearest = (0..gap)
                .map(|g| scan.range((end + g) % n))
                .fold(f64::INFINITY, f64::min);
            // A wall between two ways (the tip of the wedge between corridors that part
            // at an angle) looks narrow too; clutter stands inside one way, so the open
            // rays on both of its sides look the same way.
            // Clutter stands free: the range jumps at both of its edges (open space
            // behind it). The tip of the wall between two corridors that part at an
            // angle recedes smoothly into both corridors' walls instead.
            let jump = |closed: usize, open_ray: usize| scan.range(open_ray) - scan.range(closed);
            let same_way = jump(end, (end + n - 1) % n) >= 1.0
                && jump((end + gap - 1) % n, (end + gap) % n) >= 1.0;
            if extent > settings.clutter_max_m || nearest < 0.2 || !same_way {
                break;
            }
            len += gap + runs[j].1;
            used[j] = true;
            next = j + 1;
            if j == 0 {
                break;
            }
        }
        merged.push((start, len.min(n)));
    }
    *runs = merged;
}

/// Splits runs that dip in the middle: two corridors parting at a shallow angle leave a
/// wedge of wall whose tip is beyond `open_range_m`, so their rays form one run; the
/// tip is a clear valley of range between two far maxima.
fn split_at_valleys(scan: &Scan<'_>, runs: &mut Vec<(usize, usize)>) {
    let n = scan.ranges_m.len();
    let mut out = Vec::new();
    let mut pending: Vec<(usize, usize)> = std::mem::take(runs);
    let mut budget = 64;
    while let Some((start, len)) = pending.pop() {
        budget -= 1;
        if len < 8 || len >= n || budget == 0 {
            out.push((start, len));
            continue;
        }
        let r = |k: usize| scan.range((start + k) % n);
        let margin = len / 8;
        let (mut m, mut rm) = (margin, f64::INFINITY);
        for k in margin..len - margin {
            if r(k) < rm {
                (m, rm) = (k, r(k));
            }
        }
        let left = (0..m).map(r).fold(0.0, f64::max);
        let right = (m..len).map(r).fold(0.0, f64::max);
        if rm < 0.6 * left.min(right) && left.min(right) - rm >= 2.0 {
            pending.push((start, m));
            pending.push(((start + m + 1) % n, len - m - 1));
        } else {
            out.push((start, len));
        }
    }
    out.sort_unstable();
    *runs = out;
}

/// Joins neighbouring ways less than `same_way_deg` apart: one corridor split by clutter
/// near the robot.
fn join_close_ways(openings: &mut Vec<ScanOpening>, settings: &ScanSettings) {
    if openings.len() < 2 {
        return;
    }
    let mut changed = true;
    while changed && openings.len() >= 2 {
        changed = false;
        let n = openings.len();
        for i in 0..n {
            let j = (i + 1) % n;
            if i == j {
                break;
            }
            let (a, b) = (&openings[i], &openings[j]);
            let d = crate::geometry::bearing_difference_deg(a.bearing_deg, b.bearing_deg);
            if d < settings.same_way_deg {
                let mid = crate::geometry::wrap_deg(
                    a.bearing_deg + crate::geometry::wrap_deg(b.bearing_deg - a.bearing_deg) / 2.0,
                );
                let width_m = a.width_m + b.width_m;
                let mouth_m = [
                    (a.mouth_m[0] + b.mouth_m[0]) / 2.0,
                    (a.mouth_m[1] + b.mouth_m[1]) / 2.0,
                ];
                openings[i] = ScanOpening {
                    bearing_deg: mid,
                    width_m,
                    mouth_m,
                };
                openings.remove(j);
                changed = true;
                break;
            }
        }
    }
    openings.sort_by(|a, b| a.bearing_deg.total_cmp(&b.bearing_deg));
}

/// Ways every `open_area_step_deg` across a wide run.
fn spread(scan: &Scan<'_>, start: usize, len: usize, settings: &ScanSettings) -> Vec<ScanOpening> {
    let n = scan.ranges_m.len();
    let step_deg = scan.angle_increment_rad.abs().to_degrees();
    let span_deg = len as f64 * step_deg;
    let count = ((span_deg / settings.open_area_step_deg).floor() as usize).max(1);
    let rays_per = len / count.max(1);
    (0..count)
        .map(|k| {
            let i = (start + rays_per * k + rays_per / 2) % n;
            let (a, r) = (scan.angle(i), scan.range(i).min(settings.open_range_m));
            ScanOpening {
                bearing_deg: crate::geometry::wrap_deg(a.to_degrees()),
                width_m: f64::INFINITY.min(scan.range_max_m),
                mouth_m: [r * a.cos(), r * a.sin()],
            }
        })
        .collect()
}

/// Ray-casts a scan from `(x_m, y_m)` facing `heading_rad` against wall segments (for the
/// simulated robot and for tests): `rays` rays over the full circle starting straight
/// behind, ranges capped at `max_range_m` (as `inf`, the LaserScan way, beyond it).
pub fn ray_cast_scan(
    walls: &[[[f64; 2]; 2]],
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
    rays: usize,
    max_range_m: f64,
) -> Vec<f32> {
    let rays = rays.clamp(3, 100_000);
    (0..rays)
        .map(|i| {
            let a = full_circle_ray_rad(heading_rad, i, rays);
            let (dx, dy) = (a.cos(), a.sin());
            let hit = walls
                .iter()
                .filter_map(|[p, q]| crate::geometry::ray_segment(x_m, y_m, [dx, dy], *p, *q))
                .fold(f64::INFINITY, f64::min);
            if hit > max_range_m {
                f32::INFINITY
            } else {
                hit as f32
            }
        })
        .collect()
}

/// Walls of corridors `width` wide leaving the origin at `bearings` (degrees), each
/// `length` long and closed at its end, the junction's corners joining them: synthetic
/// junctions for tests and the detection benchmark.
pub fn junction_walls(bearings: &[f64], width: f64, length: f64) -> Vec<[[f64; 2]; 2]> {
    let h = width / 2.0;
    let mut walls = Vec::new();
    let mut sorted: Vec<f64> = bearings.to_vec();
    sorted.sort_by(f64::total_cmp);
    let corner = |a: f64, b: f64| {
        // Where the left wall of way a meets the right wall of way b.
        let gap = (b - a).rem_euclid(360.0).to_radians();
        let d = h / (gap / 2.0).sin();
        let mid = a.to_radians() + gap / 2.0;
        [d * mid.cos(), d * mid.sin()]
    };
    for (k, &b) in sorted.iter().enumerate() {
        let r = b.to_radians();
        let (ux, uy) = (r.cos(), r.sin());
        let (nx, ny) = (-uy, ux);
        let next = sorted[(k + 1) % sorted.len()];
        let prev = sorted[(k + sorted.len() - 1) % sorted.len()];
        let left_start = corner(b, next);
        let right_start = corner(prev, b);
        let left_end = [ux * length + nx * h, uy * length + ny * h];
        let right_end = [ux * length - nx * h, uy * length - ny * h];
        if sorted.len() == 1 {
            // A dead end: the corridor's closed back is just behind the robot.
            let back_left = [-ux * h + nx * h, -uy * h + ny * h];
            let back_right = [-ux * h - nx * h, -uy * h - ny * h];
            walls.push([back_left, left_end]);
            walls.push([back_right, right_end]);
            walls.push([back_left, back_right]);
        } else {
            walls.push([left_start, left_end]);
            walls.push([right_start, right_end]);
        }
        walls.push([left_end, right_end]);
    }
    walls
}

#[cfg(test)]
mod tests;
