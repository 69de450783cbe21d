//! Centre lines of walkable polygons (corridors, halls, platforms): the chordal axis of a
//! constrained Delaunay triangulation (spade), pruned of the short spurs a wall's niches
//! leave and simplified (Douglas-Peucker), as a graph of points in metres.
//!
//! Why the chordal axis: a corridor's triangles span it wall to wall once its outline is
//! densified, so the midpoints of their inner edges lie on its middle; a triangle with
//! three inner edges is where corridors meet. It needs no raster and follows any outline
//! a mapper drew, holes (pillars, light wells) included.

use geo::{Contains, Coord, Polygon};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::HashMap;

/// A centre-line graph: points (metres) and undirected edges between them.
#[derive(Clone, Debug, Default)]
pub struct Skeleton {
    pub points: Vec<[f64; 2]>,
    pub edges: Vec<(usize, usize)>,
}

/// Spurs shorter than this that end in nothing are niches in a wall, not corridors.
pub const SPUR_PRUNE_M: f64 = 1.5;
/// Douglas-Peucker tolerance on the centre lines.
const SIMPLIFY_M: f64 = 0.25;
/// The most outline points one polygon gets when densified (a 5 km outline at 1 m).
const MAX_OUTLINE_POINTS: usize = 6_000;

/// The centre lines of `polygon` (its outline densified to about `step_m`).
pub fn centre_lines(polygon: &Polygon<f64>, step_m: f64) -> Skeleton {
    let perimeter: f64 = std::iter::once(polygon.exterior())
        .chain(polygon.interiors())
        .map(ring_length)
        .sum();
    if !perimeter.is_finite() || perimeter <= 0.0 {
        return Skeleton::default();
    }
    let step = step_m.max(perimeter / MAX_OUTLINE_POINTS as f64).max(0.05);
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = Default::default();
    for ring in std::iter::once(polygon.exterior()).chain(polygon.interiors()) {
        let points = densify(&ring.0, step);
        let mut handles = Vec::with_capacity(points.len());
        for p in points {
            if let Ok(h) = cdt.insert(Point2::new(p.x, p.y)) {
                handles.push(h);
            }
        }
        for pair in handles.windows(2) {
            if pair[0] != pair[1] {
                // A constraint crossing another (a self-touching outline) is left out
                // rather than panicking; the triangles there are judged by containment.
                cdt.try_add_constraint(pair[0], pair[1]);
            }
        }
    }
    let inside: Vec<bool> = {
        let mut inside = vec![false; cdt.num_all_faces()];
        for face in cdt.inner_faces() {
            let c = face.center();
            inside[face.fix().index()] = polygon.contains(&Coord { x: c.x, y: c.y });
        }
        inside
    };
    let mut skeleton = Skeleton::default();
    let mut midpoint_of: HashMap<usize, usize> = HashMap::new();
    let mut midpoint = |skeleton: &mut Skeleton, edge: usize, p: [f64; 2]| {
        *midpoint_of.entry(edge).or_insert_with(|| {
            skeleton.points.push(p);
            skeleton.points.len() - 1
        })
    };
    for face in cdt.inner_faces() {
        if !inside[face.fix().index()] {
            continue;
        }
        let mut inner = Vec::with_capacity(3);
        for edge in face.adjacent_edges() {
            let other = edge.rev().face();
            let other_inside = other.as_inner().is_some_and(|f| inside[f.fix().index()]);
            if !edge.is_constraint_edge() && other_inside {
                let c = edge.as_undirected().center();
                inner.push((edge.as_undirected().fix().index(), [c.x, c.y]));
            }
        }
        match inner.as_slice() {
            [(a, pa), (b, pb)] => {
                let (a, b) = (
                    midpoint(&mut skeleton, *a, *pa),
                    midpoint(&mut skeleton, *b, *pb),
                );
                skeleton.edges.push((a, b));
            }
            [_, _, _] => {
                let c = face.center();
                skeleton.points.push([c.x, c.y]);
                let hub = skeleton.points.len() - 1;
                for (e, p) in &inner {
                    let m = midpoint(&mut skeleton, *e, *p);
                    skeleton.edges.push((hub, m));
                }
            }
            [] => {
                let c = face.center();
                skeleton.points.push([c.x, c.y]);
            }
            _ => {} // one inner edge: the end of a corridor, reached by its midpoint
        }
    }
    simplify(&prune(&skeleton, SPUR_PRUNE_M), SIMPLIFY_M)
}

fn ring_length(ring: &geo::LineString<f64>) -> f64 {
    ring.0
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum()
}

/// The ring's points with extra points so no step is longer than `step` (closed rings
/// keep their closing point).
fn densify(ring: &[Coord<f64>], step: f64) -> Vec<Coord<f64>> {
    let mut out = Vec::new();
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        let length = (b.x - a.x).hypot(b.y - a.y);
        let pieces = ((length / step).ceil() as usize).clamp(1, MAX_OUTLINE_POINTS);
        for i in 0..pieces {
            let t = i as f64 / pieces as f64;
            out.push(Coord {
                x: a.x + t * (b.x - a.x),
                y: a.y + t * (b.y - a.y),
            });
        }
    }
    if let Some(last) = ring.last() {
        out.push(*last);
    }
    out
}

fn adjacency(skeleton: &Skeleton) -> Vec<Vec<usize>> {
    let mut adjacent = vec![Vec::new(); skeleton.points.len()];
    for &(a, b) in &skeleton.edges {
        if a != b && !adjacent[a].contains(&b) {
            adjacent[a].push(b);
            adjacent[b].push(a);
        }
    }
    adjacent
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// Removes branches shorter than `min_m` from a leaf to a junction (twice: a niche beside
/// a niche), keeping every point that is on no such branch.
pub fn prune(skeleton: &Skeleton, min_m: f64) -> Skeleton {
    let mut adjacent = adjacency(skeleton);
    let mut removed = vec![false; skeleton.points.len()];
    for _ in 0..2 {
        let leaves: Vec<usize> = (0..adjacent.len())
            .filter(|&n| !removed[n] && adjacent[n].len() == 1)
            .collect();
        for leaf in leaves {
            if removed[leaf] || adjacent[leaf].len() != 1 {
                continue;
            }
            // Walk to the first point that is no plain link.
            let mut branch = vec![leaf];
            let mut length = 0.0;
            let (mut prev, mut here) = (leaf, adjacent[leaf][0]);
            while adjacent[here].len() == 2 && length < min_m {
                length += distance(skeleton.points[prev], skeleton.points[here]);
                branch.push(here);
                let next = if adjacent[here][0] == prev {
                    adjacent[here][1]
                } else {
                    adjacent[here][0]
                };
                (prev, here) = (here, next);
            }
            length += distance(skeleton.points[prev], skeleton.points[here]);
            if adjacent[here].len() >= 3 && length < min_m {
                for &n in &branch {
                    removed[n] = true;
                    for m in std::mem::take(&mut adjacent[n]) {
                        adjacent[m].retain(|&k| k != n);
                    }
                }
            }
        }
    }
    rebuild(skeleton, &adjacent, &removed)
}

fn rebuild(skeleton: &Skeleton, adjacent: &[Vec<usize>], removed: &[bool]) -> Skeleton {
    let mut index = vec![usize::MAX; skeleton.points.len()];
    let mut out = Skeleton::default();
    for (n, p) in skeleton.points.iter().enumerate() {
        if !removed[n] {
            index[n] = out.points.len();
            out.points.push(*p);
        }
    }
    for (a, ns) in adjacent.iter().enumerate() {
        for &b in ns {
            if a < b && index[a] != usize::MAX && index[b] != usize::MAX {
                out.edges.push((index[a], index[b]));
            }
        }
    }
    out
}

/// Drops the links of each chain between junctions and ends that lie within `tolerance_m`
/// of the chain's simplified line (Douglas-Peucker).
pub fn simplify(skeleton: &Skeleton, tolerance_m: f64) -> Skeleton {
    let adjacent = adjacency(skeleton);
    let key = |n: usize| adjacent[n].len() != 2;
    let mut removed = vec![false; skeleton.points.len()];
    let mut visited_edge: std::collections::HashSet<(usize, usize)> = Default::default();
    let mut new_edges = Vec::new();
    let mut starts: Vec<usize> = (0..adjacent.len()).filter(|&n| key(n)).collect();
    // A closed loop with no junction on it starts anywhere on it.
    let mut on_chain = vec![false; adjacent.len()];
    for round in 0..2 {
        for &start in &starts {
            for &first in &adjacent[start] {
                if visited_edge.contains(&(start.min(first), start.max(first))) {
                    continue;
                }
                let mut chain = vec![start];
                let (mut prev, mut here) = (start, first);
                loop {
                    visited_edge.insert((prev.min(here), prev.max(here)));
                    chain.push(here);
                    on_chain[here] = true;
                    if key(here) || here == start || chain.len() > adjacent.len() {
                        break;
                    }
                    let next = if adjacent[here][0] == prev {
                        adjacent[here][1]
                    } else {
                        adjacent[here][0]
                    };
                    (prev, here) = (here, next);
                }
                on_chain[start] = true;
                let kept = douglas_peucker(&chain, &skeleton.points, tolerance_m);
                for n in &chain {
                    if !kept.contains(n) {
                        removed[*n] = true;
                    }
                }
                for pair in kept.windows(2) {
                    new_edges.push((pair[0], pair[1]));
                }
            }
        }
        if round == 0 {
            starts = (0..adjacent.len())
                .filter(|&n| !on_chain[n] && adjacent[n].len() == 2)
                .take(1)
                .collect();
            // Further junction-free loops are rare; each is found on a later call's turn.
        }
    }
    let mut out_adjacent = vec![Vec::new(); skeleton.points.len()];
    for (a, b) in new_edges {
        if a != b && !out_adjacent[a].contains(&b) {
            out_adjacent[a].push(b);
            out_adjacent[b].push(a);
        }
    }
    // Points on no chain (isolated points) stay as they are.
    rebuild(skeleton, &out_adjacent, &removed)
}

fn douglas_peucker(chain: &[usize], points: &[[f64; 2]], tolerance_m: f64) -> Vec<usize> {
    if chain.len() <= 2 {
        return chain.to_vec();
    }
    let (a, b) = (points[chain[0]], points[chain[chain.len() - 1]]);
    let (mut worst, mut worst_d) = (0, -1.0);
    for (i, &n) in chain.iter().enumerate().take(chain.len() - 1).skip(1) {
        let d = point_segment_distance(points[n], a, b);
        if d > worst_d {
            (worst, worst_d) = (i, d);
        }
    }
    if worst_d <= tolerance_m && chain[0] != chain[chain.len() - 1] {
        return vec![chain[0], chain[chain.len() - 1]];
    }
    let mut left = douglas_peucker(&chain[..=worst], points, tolerance_m);
    let right = douglas_peucker(&chain[worst..], points, tolerance_m);
    left.pop();
    left.extend(right);
    left
}

/// Distance from `p` to the segment `a`-`b`.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    distance(p, closest_on_segment(p, a, b).0)
}

/// The point of segment `a`-`b` nearest `p`, and how far along (0 to 1) it is.
pub fn closest_on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> ([f64; 2], f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length_2 = dx * dx + dy * dy;
    if length_2 <= 1e-18 {
        return (a, 0.0);
    }
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length_2).clamp(0.0, 1.0);
    ([a[0] + t * dx, a[1] + t * dy], t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{polygon, LineString};

    fn degree_histogram(s: &Skeleton) -> [usize; 4] {
        let adjacent = adjacency(s);
        let mut h = [0; 4];
        for a in adjacent {
            h[a.len().min(3)] += 1;
        }
        h
    }

    #[test]
    fn a_straight_corridor_has_one_centre_line_down_its_middle() {
        let corridor =
            polygon![(x: 0.0, y: 0.0), (x: 30.0, y: 0.0), (x: 30.0, y: 2.0), (x: 0.0, y: 2.0)];
        let s = centre_lines(&corridor, 0.75);
        assert!(!s.edges.is_empty());
        // Within a corridor's width of its ends the last triangles fan into the corners.
        for p in s.points.iter().filter(|p| p[0] > 2.0 && p[0] < 28.0) {
            assert!((p[1] - 1.0).abs() < 0.3, "{p:?} is off the middle");
        }
        let xs: Vec<f64> = s.points.iter().map(|p| p[0]).collect();
        let (lo, hi) = xs
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
        assert!(lo < 2.0 && hi > 28.0, "covers {lo}..{hi}");
        // One chain: two ends and no junction once simplified.
        assert_eq!(degree_histogram(&s)[3], 0);
        assert_eq!(degree_histogram(&s)[1], 2);
    }

    #[test]
    fn a_t_junction_meets_in_one_point() {
        // A 40 m corridor with a 20 m branch off its middle, 2 m wide.
        let t = Polygon::new(
            LineString::from(vec![
                (0.0, 0.0),
                (40.0, 0.0),
                (40.0, 2.0),
                (21.0, 2.0),
                (21.0, 22.0),
                (19.0, 22.0),
                (19.0, 2.0),
                (0.0, 2.0),
            ]),
            vec![],
        );
        let s = centre_lines(&t, 0.75);
        let h = degree_histogram(&s);
        assert_eq!(h[3], 1, "one junction: {h:?}");
        assert_eq!(h[1], 3, "three ends: {h:?}");
        let adjacent = adjacency(&s);
        let junction = (0..s.points.len())
            .find(|&n| adjacent[n].len() == 3)
            .unwrap();
        let j = s.points[junction];
        assert!(
            (j[0] - 20.0).abs() < 1.5 && (j[1] - 1.0).abs() < 1.5,
            "{j:?}"
        );
    }

    #[test]
    fn a_hall_with_a_pillar_goes_round_it() {
        let hall = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (12.0, 0.0), (12.0, 12.0), (0.0, 12.0)]),
            vec![LineString::from(vec![
                (5.0, 5.0),
                (7.0, 5.0),
                (7.0, 7.0),
                (5.0, 7.0),
            ])],
        );
        let s = centre_lines(&hall, 0.75);
        // No point of the centre line inside the pillar, and it closes round it.
        for p in &s.points {
            assert!(
                !(p[0] > 5.0 && p[0] < 7.0 && p[1] > 5.0 && p[1] < 7.0),
                "{p:?}"
            );
        }
        assert!(s.edges.len() >= s.points.len(), "a loop round the pillar");
    }

    #[test]
    fn degenerate_outlines_give_nothing_and_do_not_panic() {
        let empty = Polygon::new(LineString::from(Vec::<(f64, f64)>::new()), vec![]);
        assert!(centre_lines(&empty, 0.75).edges.is_empty());
        let line = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (5.0, 0.0), (10.0, 0.0)]),
            vec![],
        );
        assert!(centre_lines(&line, 0.75).edges.is_empty());
        let bow_tie = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]),
            vec![],
        );
        let _ = centre_lines(&bow_tie, 0.75);
        let huge = polygon![(x: 0.0, y: 0.0), (x: 1e7, y: 0.0), (x: 1e7, y: 1.0), (x: 0.0, y: 1.0)];
        let s = centre_lines(&huge, 0.75);
        assert!(s.points.len() < 20_000);
    }
}
