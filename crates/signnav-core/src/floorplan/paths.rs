//! Shortest-path queries on the walkable graph: distance fields towards targets
//! (multi-source Dijkstra on the reversed graph) and the first step of a cheapest path
//! down a field.
//!
//! A field is searched whole ([`FloorPlan::distances_to`]) or only as far as a question
//! needs ([`FloorPlan::distances_within`], [`FloorPlan::distances_reaching`]): a board
//! lists the rooms near it, and a cue is checked where its board stands, so a building of
//! thousands of junctions need not search every place's field over the whole building.
//! A bounded search settles the same nodes in the same order as the whole one and stops
//! early, so every distance it keeps is bit-identical to the whole field's, and the first
//! step from a node it settled is the same edge (the step's end is nearer the targets, so
//! it was settled too).

use super::*;

/// Distances towards a field's targets, read at a node (`f64::INFINITY` where the field
/// does not reach): a whole field (`[f64]`, indexed by node) or a [`NearField`].
pub trait DistanceField {
    fn at(&self, node: usize) -> f64;
}

impl DistanceField for [f64] {
    fn at(&self, node: usize) -> f64 {
        self.get(node).copied().unwrap_or(f64::INFINITY)
    }
}

impl DistanceField for Vec<f64> {
    fn at(&self, node: usize) -> f64 {
        self.as_slice().at(node)
    }
}

/// A distance field known within a radius of its targets; beyond, `f64::INFINITY`.
/// Kept as a list of the nodes it reaches, or indexed by node where it reaches most of
/// the building (a lookup is then an index, not a binary search).
#[derive(Clone, Debug)]
pub enum NearField {
    /// Settled nodes ascending, with their distances.
    Sparse {
        nodes: Vec<u32>,
        distances_m: Vec<f64>,
    },
    /// Indexed by node, `f64::INFINITY` beyond the radius.
    Dense(Vec<f64>),
}

impl NearField {
    /// From the settled `(node, distance)` of a search over `of` nodes.
    fn from_settled(mut settled: Vec<(u32, f64)>, of: usize) -> Self {
        if 2 * settled.len() >= of {
            let mut dense = vec![f64::INFINITY; of];
            for (n, d) in settled {
                dense[n as usize] = d;
            }
            return NearField::Dense(dense);
        }
        settled.sort_unstable_by_key(|&(n, _)| n);
        NearField::Sparse {
            nodes: settled.iter().map(|&(n, _)| n).collect(),
            distances_m: settled.iter().map(|&(_, d)| d).collect(),
        }
    }

    /// The nodes it reaches and their distances, by node.
    pub fn iter(&self) -> Box<dyn Iterator<Item = (usize, f64)> + '_> {
        match self {
            NearField::Sparse { nodes, distances_m } => Box::new(
                nodes
                    .iter()
                    .zip(distances_m)
                    .map(|(&n, &d)| (n as usize, d)),
            ),
            NearField::Dense(dense) => Box::new(
                dense
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.is_finite())
                    .map(|(n, &d)| (n, d)),
            ),
        }
    }
}

impl DistanceField for NearField {
    fn at(&self, node: usize) -> f64 {
        match self {
            NearField::Sparse { nodes, distances_m } => u32::try_from(node)
                .ok()
                .and_then(|n| nodes.binary_search(&n).ok())
                .map_or(f64::INFINITY, |i| distances_m[i]),
            NearField::Dense(dense) => dense.at(node),
        }
    }
}

/// A search's working distances, reused between searches so that a bounded one costs
/// what it settles, not the size of the building.
struct Scratch {
    dist: Vec<f64>,
    touched: Vec<usize>,
}

impl Scratch {
    fn new(nodes: usize) -> Self {
        Scratch {
            dist: vec![f64::INFINITY; nodes],
            touched: Vec::new(),
        }
    }

    fn reset(&mut self) {
        for n in self.touched.drain(..) {
            self.dist[n] = f64::INFINITY;
        }
    }
}

impl FloorPlan {
    /// What taking the edge costs a robot in distance travelled: its length, or its cost
    /// where that is more (a lift or stairs, whose geometry is a point). The simulator
    /// charges this, and SPL's shortest path is measured in it, so both sides of SPL are
    /// one length.
    pub fn travel_m(edge: &FloorEdge) -> f64 {
        edge.cost_m.max(edge.length_m)
    }

    /// Shortest travel (`travel_m`) from every node to the nearest of `targets`: the
    /// shortest path of SPL.
    pub fn travel_distances_to(&self, targets: &[usize]) -> Vec<f64> {
        self.distances_by(targets, |_, e| Self::travel_m(e))
    }

    /// Cost of the cheapest walkable path from every node to any of `targets`
    /// (planning). `f64::INFINITY` where unreachable.
    pub fn distances_to(&self, targets: &[usize]) -> Vec<f64> {
        self.distances_by(targets, |_, e| e.cost_m)
    }

    /// [`FloorPlan::distances_to`] with some edges (indices) closed.
    pub fn distances_avoiding(
        &self,
        targets: &[usize],
        closed: &std::collections::BTreeSet<usize>,
    ) -> Vec<f64> {
        self.distances_by(targets, |i, e| {
            if closed.contains(&i) {
                f64::INFINITY
            } else {
                e.cost_m
            }
        })
    }

    fn distances_by(
        &self,
        targets: &[usize],
        weight: impl Fn(usize, &FloorEdge) -> f64,
    ) -> Vec<f64> {
        let mut scratch = Scratch::new(self.nodes.len());
        self.search(targets, weight, &mut scratch, |_, _| true);
        scratch.dist
    }

    /// [`FloorPlan::distances_to`] for each `(targets, radius_m)`, known only within
    /// `radius_m` of the targets; each searched as it is drawn.
    pub fn distances_within<'a>(
        &'a self,
        searches: impl IntoIterator<Item = (&'a [usize], f64)> + 'a,
    ) -> impl Iterator<Item = NearField> + 'a {
        let mut scratch = Scratch::new(self.nodes.len());
        searches.into_iter().map(move |(targets, radius_m)| {
            self.near_field(targets, &mut scratch, |_, cost| cost <= radius_m)
        })
    }

    /// [`FloorPlan::distances_to`] for each `(targets, anchors)`, searched as far as its
    /// anchors need: every node as near the targets as the farthest reachable anchor is
    /// exact, the rest `f64::INFINITY`. The first step of a cheapest path from an anchor
    /// ([`FloorPlan::first_edge_towards`], [`FloorPlan::path_bearing_deg`]) is then the
    /// same as on the whole field. Each is searched as it is drawn.
    pub fn distances_reaching<'a>(
        &'a self,
        searches: impl IntoIterator<Item = (&'a [usize], &'a [usize])> + 'a,
    ) -> impl Iterator<Item = NearField> + 'a {
        let mut scratch = Scratch::new(self.nodes.len());
        searches.into_iter().map(move |(targets, anchors)| {
            let mut waiting: std::collections::HashSet<usize> = anchors
                .iter()
                .copied()
                .filter(|&a| a < self.nodes.len())
                .collect();
            let mut reach = f64::INFINITY;
            self.near_field(targets, &mut scratch, |node, cost| {
                if waiting.is_empty() && cost > reach {
                    return false;
                }
                if waiting.remove(&node) && waiting.is_empty() {
                    reach = cost;
                }
                true
            })
        })
    }

    /// The route-cost field towards `targets` over the nodes settled while
    /// `keep(node, distance)` says so, in a [`NearField`]; `scratch` is left clean.
    fn near_field(
        &self,
        targets: &[usize],
        scratch: &mut Scratch,
        mut keep: impl FnMut(usize, f64) -> bool,
    ) -> NearField {
        let mut settled: Vec<(u32, f64)> = Vec::new();
        self.search(
            targets,
            |_, e| e.cost_m,
            scratch,
            |node, cost| {
                // Node indices are bounded far below u32::MAX by the plan's size limits.
                let Ok(n) = u32::try_from(node) else {
                    return false;
                };
                let go_on = keep(node, cost);
                if go_on {
                    settled.push((n, cost));
                }
                go_on
            },
        );
        scratch.reset();
        NearField::from_settled(settled, self.nodes.len())
    }

    /// Dijkstra from `targets` over the reversed graph, settling nodes nearest first
    /// while `settle(node, distance)` says to go on (it is asked once per node).
    fn search(
        &self,
        targets: &[usize],
        weight: impl Fn(usize, &FloorEdge) -> f64,
        scratch: &mut Scratch,
        mut settle: impl FnMut(usize, f64) -> bool,
    ) {
        let dist = &mut scratch.dist;
        let mut heap = BinaryHeap::new();
        for &t in targets {
            if t < dist.len() && dist[t] != 0.0 {
                scratch.touched.push(t);
                dist[t] = 0.0;
                heap.push(HeapEntry { cost: 0.0, node: t });
            }
        }
        while let Some(HeapEntry { cost, node }) = heap.pop() {
            if cost > dist[node] {
                continue;
            }
            if !settle(node, cost) {
                break;
            }
            for e in self
                .graph
                .edges_directed(NodeIndex::new(node), GraphDirection::Incoming)
            {
                let from = e.source().index();
                let next = cost + weight(*e.weight(), &self.edges[*e.weight()]);
                if next < dist[from] {
                    if dist[from] == f64::INFINITY {
                        scratch.touched.push(from);
                    }
                    dist[from] = next;
                    heap.push(HeapEntry {
                        cost: next,
                        node: from,
                    });
                }
            }
        }
    }

    /// The first edge of a cheapest path from `from` given a distance field from
    /// [`FloorPlan::distances_to`], ties broken by edge id. `None` at a target or when
    /// nothing is reachable.
    pub fn first_edge_towards<F: DistanceField + ?Sized>(
        &self,
        from: usize,
        distances: &F,
    ) -> Option<usize> {
        self.first_edge_avoiding(from, distances, &std::collections::BTreeSet::new())
    }

    /// [`FloorPlan::first_edge_towards`] over the edges not in `closed`.
    pub fn first_edge_avoiding<F: DistanceField + ?Sized>(
        &self,
        from: usize,
        distances: &F,
        closed: &std::collections::BTreeSet<usize>,
    ) -> Option<usize> {
        if from >= self.nodes.len() {
            return None;
        }
        let here = distances.at(from);
        if here == 0.0 || !here.is_finite() {
            return None;
        }
        let open: Vec<usize> = self
            .outgoing_walkable(from)
            .into_iter()
            .filter(|e| !closed.contains(e))
            .collect();
        open.into_iter().min_by(|&a, &b| {
            let ca = self.edges[a].cost_m + distances.at(self.edge_end(a));
            let cb = self.edges[b].cost_m + distances.at(self.edge_end(b));
            ca.total_cmp(&cb)
                .then(self.edges[a].id.cmp(&self.edges[b].id))
        })
    }

    /// The level change of the first edge of a cheapest path from `from` (0 when it stays
    /// on the level, or at a target): a board at a lift or stairs signs such a place up
    /// or down, not along the corridor it will reach on the other level.
    pub fn first_level_change<F: DistanceField + ?Sized>(&self, from: usize, distances: &F) -> i64 {
        self.first_edge_towards(from, distances).map_or(0, |e| {
            self.nodes[self.edge_end(e)].level - self.nodes[from].level
        })
    }

    /// Bearing (degrees) of the first edge with a bearing along a cheapest path from
    /// `from` towards the targets of `distances`.
    pub fn path_bearing_deg<F: DistanceField + ?Sized>(
        &self,
        from: usize,
        distances: &F,
    ) -> Option<f64> {
        let mut node = from;
        for _ in 0..self.nodes.len() {
            let edge = self.first_edge_towards(node, distances)?;
            if let Some(b) = self.edge_bearing_deg(edge) {
                return Some(b);
            }
            node = self.edge_end(edge);
        }
        None
    }
}

#[derive(PartialEq)]
struct HeapEntry {
    cost: f64,
    node: usize,
}
impl Eq for HeapEntry {}
impl Ord for HeapEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then(other.node.cmp(&self.node))
    }
}
impl PartialOrd for HeapEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::generate::{generate, GenerateOptions};
    use proptest::prelude::*;

    fn building(seed: u64) -> FloorPlan {
        let value = generate(&GenerateOptions::mixed(seed)).unwrap();
        parse_floor_plan(&value.to_string(), "generated").unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// On generated buildings of seeds no rule was tuned on, a field searched within a
        /// radius is the whole field there (bit for bit) and nothing beyond it; a field
        /// searched as far as some anchors gives each anchor the whole field's first step
        /// and bearing, and never a distance the whole field does not have.
        #[test]
        fn bounded_fields_are_the_whole_field_where_they_reach(
            seed in 960_000u64..960_200,
            place in 0usize..1000,
            radius_m in 0.0f64..400.0,
            anchor_picks in proptest::collection::vec(0usize..100_000, 1..6),
        ) {
            let plan = building(seed);
            let targets = &plan.places[place % plan.places.len()].access_nodes;
            let whole = plan.distances_to(targets);
            let near = plan.distances_within([(targets.as_slice(), radius_m)]).next().unwrap();
            for (node, d) in whole.iter().enumerate() {
                let want = if *d <= radius_m { *d } else { f64::INFINITY };
                prop_assert_eq!(near.at(node).to_bits(), want.to_bits(), "node {}", node);
            }
            prop_assert_eq!(near.iter().count(), whole.iter().filter(|d| **d <= radius_m).count());
            let anchors: Vec<usize> = anchor_picks.iter().map(|a| a % plan.nodes.len()).collect();
            let reaching = plan
                .distances_reaching([(targets.as_slice(), anchors.as_slice())])
                .next()
                .unwrap();
            for &a in &anchors {
                prop_assert_eq!(reaching.at(a).to_bits(), whole[a].to_bits());
                prop_assert_eq!(plan.first_edge_towards(a, &reaching), plan.first_edge_towards(a, &whole));
                prop_assert_eq!(
                    plan.path_bearing_deg(a, &reaching).map(f64::to_bits),
                    plan.path_bearing_deg(a, &whole).map(f64::to_bits)
                );
                prop_assert_eq!(plan.first_level_change(a, &reaching), plan.first_level_change(a, &whole));
            }
            for (node, d) in reaching.iter() {
                prop_assert_eq!(d.to_bits(), whole[node].to_bits());
            }
        }
    }

    /// A field kept sparse and one kept by node read the same.
    #[test]
    fn sparse_and_dense_fields_read_the_same() {
        let settled = vec![(3u32, 1.5), (0, 0.0), (1, 4.25)];
        let sparse = NearField::from_settled(settled.clone(), 100);
        let dense = NearField::from_settled(settled, 4);
        assert!(matches!(sparse, NearField::Sparse { .. }));
        assert!(matches!(dense, NearField::Dense(_)));
        for field in [&sparse, &dense] {
            assert_eq!([0, 1, 3].map(|n| field.at(n)), [0.0, 4.25, 1.5]);
            assert_eq!(field.at(2), f64::INFINITY);
            assert_eq!(field.at(usize::MAX), f64::INFINITY);
            assert_eq!(
                field.iter().collect::<Vec<_>>(),
                vec![(0, 0.0), (1, 4.25), (3, 1.5)]
            );
        }
    }
}
