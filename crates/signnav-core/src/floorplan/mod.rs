//! Floor plans: loading and validating Nav2 Route Server GeoJSON with our metadata
//! (docs/FORMATS.md section 2), the walkable route graph, places, signs, walls, and the
//! shortest-path queries everything else is built on.

pub mod check;
pub mod cue_targets;
pub mod fields;
pub mod generate;
mod load;
mod paths;
pub mod perturb;
pub mod place_index;
mod route_grid;
pub mod signage;

use crate::cue::{place_name_similarity, Cue, PLACE_MATCH_THRESHOLD};
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use petgraph::Direction as GraphDirection;
use serde::Serialize;
use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};
use std::path::Path;

pub use load::{load_floor_plan_file, parse_floor_plan};
pub use paths::{DistanceField, NearField};

/// The hospital fixture, embedded so the default mission needs no files.
pub const DEFAULT_MAP_GEOJSON: &str = include_str!("../../../../maps/hospital.geojson");

/// A node feature (a route node or a place).
#[derive(Clone, Debug, Serialize)]
pub struct FloorNode {
    pub id: i64,
    pub x_m: f64,
    pub y_m: f64,
    pub level: i64,
    pub kind: String,
    pub node_type: Option<String>,
    pub name: Option<String>,
    pub aliases: Vec<String>,
    pub category: Option<String>,
}

/// A directed edge feature.
#[derive(Clone, Debug, Serialize)]
pub struct FloorEdge {
    pub id: i64,
    pub start_id: i64,
    pub end_id: i64,
    /// The route cost (Nav2's `cost`; the geometric length where absent): what planning
    /// minimises.
    pub cost_m: f64,
    /// Length of the geometry, metres.
    pub length_m: f64,
    pub walkable: bool,
    pub edge_type: Option<String>,
    /// The geometry as one polyline, from the start node to the end node.
    pub points: Vec<[f64; 2]>,
}

/// A sign board feature.
#[derive(Clone, Debug, Serialize)]
pub struct SignFeature {
    pub id: i64,
    pub x_m: f64,
    pub y_m: f64,
    pub level: i64,
    pub facing_deg: f64,
    pub cues: Vec<Cue>,
    pub size_m: [f64; 2],
    pub height_m: f64,
    pub reading: Option<Vec<Cue>>,
    pub source: Option<serde_json::Value>,
    /// Share of the board's height hidden from below by something in front of it (a
    /// person, a trolley, a pillar), 0 to 0.9; drawn by the rendered camera.
    pub occlusion: f64,
}

impl FloorPlan {
    /// Every place's name, in file order (what prompts and the trigger look for).
    pub fn place_names(&self) -> Vec<String> {
        self.places.iter().map(|p| p.name.clone()).collect()
    }

    /// The same building with every board taken down: the benchmark's measure of what the
    /// boards are worth runs the same episodes on it.
    pub fn without_signs(&self) -> FloorPlan {
        let mut bare = self.clone();
        bare.signs.clear();
        bare
    }
}

impl SignFeature {
    /// The key a VLM replay server knows this sign by: its dataset crop name
    /// (`<image stem>_<object index>`, as the benchmark keys crops) when the board copies a
    /// real one (`metadata.source`), else `sign-<id>`.
    pub fn replay_key(&self) -> String {
        let source = self.source.as_ref();
        let image = source
            .and_then(|s| s.get("image"))
            .and_then(serde_json::Value::as_str);
        let object = source
            .and_then(|s| s.get("object"))
            .and_then(serde_json::Value::as_i64);
        match (image, object) {
            (Some(image), Some(object)) => {
                let stem = std::path::Path::new(image)
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or(image);
                format!("{stem}_{object}")
            }
            _ => format!("sign-{}", self.id),
        }
    }
}

/// A wall: a polyline that blocks line of sight.
#[derive(Clone, Debug, Serialize)]
pub struct Wall {
    pub id: Option<i64>,
    pub level: i64,
    pub points: Vec<[f64; 2]>,
}

/// A place: a named node and the route nodes through which it is reached.
#[derive(Clone, Debug, Serialize)]
pub struct Place {
    /// Index into [`FloorPlan::nodes`].
    pub node: usize,
    pub name: String,
    pub aliases: Vec<String>,
    pub category: Option<String>,
    /// Route nodes (indices into `nodes`) standing for the place: the node itself when it
    /// has walkable edges, else its portals (nodes joined to it by non-walkable edges that
    /// have walkable edges themselves), as SignLoc graphs link rooms to doors.
    pub access_nodes: Vec<usize>,
}

/// Categories of places that are areas people head for (a wing, an entrance, the lifts),
/// not a room behind one door: they carry no door plate and are signed from afar.
pub const AREA_CATEGORIES: [&str; 14] = [
    "building",
    "wing",
    "area",
    "exit",
    "entrance",
    "lift",
    "elevator",
    "stairs",
    "escalator",
    "taxi",
    "lobby",
    "car_park",
    "parking",
    "platform",
];

impl Place {
    /// Whether the place is an area ([`AREA_CATEGORIES`]) rather than a room: an area has
    /// no door plate; a place with no category is a room.
    pub fn is_area(&self) -> bool {
        self.category
            .as_deref()
            .is_some_and(|c| AREA_CATEGORIES.contains(&c.to_ascii_lowercase().as_str()))
    }

    /// Whether the place is a department or a shop: named, with no category, and not a
    /// numbered room ("Cardiology", "Cafe"; not "Room 214" or "Ward 3"). A building puts
    /// its name over the entrance (`signage`), besides the door plate a room has.
    pub fn is_department(&self) -> bool {
        self.category.is_none() && crate::room_range::RoomNumber::in_name(&self.name).is_none()
    }

    /// Whether wayfinding signs it from afar (`signage`): areas, and toilets, which every
    /// visitor may need from anywhere.
    pub fn is_major_destination(&self) -> bool {
        self.is_area()
            || self
                .category
                .as_deref()
                .is_some_and(|c| c.eq_ignore_ascii_case("toilet"))
    }
}

/// Something the loader accepted but the user should know about.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FloorPlanWarning {
    pub feature_id: Option<i64>,
    pub message: String,
}

/// A loaded, validated floor plan.
#[derive(Clone, Debug)]
pub struct FloorPlan {
    pub name: String,
    pub nodes: Vec<FloorNode>,
    pub edges: Vec<FloorEdge>,
    pub signs: Vec<SignFeature>,
    pub walls: Vec<Wall>,
    pub places: Vec<Place>,
    pub warnings: Vec<FloorPlanWarning>,
    /// Walkable edges only; node weights are indices into `nodes`, edge weights into `edges`.
    graph: DiGraph<usize, usize>,
    node_index_by_id: BTreeMap<i64, usize>,
    /// The route nodes by position, for nearest-node queries.
    route_grid: route_grid::RouteGrid,
}

/// Why a floor plan was rejected.
#[derive(Debug, thiserror::Error)]
pub enum FloorPlanError {
    /// No file there; `nearest` is the nearest-named `*.geojson` beside it, if any.
    #[error("no floor plan at {path}{}", nearest.as_ref().map(|n| format!(": did you mean {n}?")).unwrap_or_default())]
    NotFound {
        path: String,
        nearest: Option<String>,
    },
    #[error("cannot read floor plan {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("floor plan is not valid JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("floor plan rejected:\n{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid { problems: Vec<FeatureProblem> },
}

/// One reason a floor plan was rejected, naming the feature.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeatureProblem {
    pub feature_id: Option<i64>,
    /// Position of the feature in the `features` array, for features without a usable id.
    pub feature_index: usize,
    pub reason: String,
}

impl std::fmt::Display for FeatureProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.feature_id {
            Some(id) => write!(f, "feature id {id}: {}", self.reason),
            None => write!(
                f,
                "feature #{} (no id): {}",
                self.feature_index, self.reason
            ),
        }
    }
}

/// Edges no longer than this are vertical moves (lifts, stairs drawn as points) and have
/// no usable bearing.
const MIN_BEARING_LENGTH_M: f64 = 0.05;

impl FloorPlan {
    /// Loads and validates a floor plan file.
    pub fn load(path: &Path) -> Result<FloorPlan, FloorPlanError> {
        load_floor_plan_file(path)
    }

    pub fn node_index(&self, id: i64) -> Option<usize> {
        self.node_index_by_id.get(&id).copied()
    }

    /// Route nodes: nodes with at least one walkable edge.
    pub fn is_route_node(&self, node: usize) -> bool {
        self.graph
            .edges_directed(NodeIndex::new(node), GraphDirection::Outgoing)
            .next()
            .is_some()
            || self
                .graph
                .edges_directed(NodeIndex::new(node), GraphDirection::Incoming)
                .next()
                .is_some()
    }

    pub fn route_nodes(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.nodes.len()).filter(|&n| self.is_route_node(n))
    }

    /// Walkable edges leaving a node, as indices into `edges`, sorted by edge id.
    /// The route nodes from which a walkable edge arrives at `node`, in edge order.
    /// The start nodes of the walkable edges into `node`, in the order of the edges.
    pub fn incoming_walkable_starts(&self, node: usize) -> Vec<usize> {
        if node >= self.nodes.len() {
            return Vec::new();
        }
        // The graph holds the walkable edges (a scan of every edge here made signing a
        // building quadratic in its size).
        let mut into: Vec<(usize, usize)> = self
            .graph
            .edges_directed(NodeIndex::new(node), GraphDirection::Incoming)
            .map(|e| (*e.weight(), e.source().index()))
            .collect();
        into.sort_unstable();
        into.into_iter().map(|(_, start)| start).collect()
    }

    pub fn outgoing_walkable(&self, node: usize) -> Vec<usize> {
        let mut out: Vec<usize> = self
            .graph
            .edges_directed(NodeIndex::new(node), GraphDirection::Outgoing)
            .map(|e| *e.weight())
            .collect();
        out.sort_by_key(|&e| self.edges[e].id);
        out
    }

    pub fn walkable_edge_count(&self) -> usize {
        self.graph.edge_count()
    }

    /// Number of distinct neighbours over walkable edges in either direction.
    pub fn walkable_degree(&self, node: usize) -> usize {
        let mut neighbours: Vec<usize> = self
            .graph
            .neighbors_undirected(NodeIndex::new(node))
            .map(|n| n.index())
            .collect();
        neighbours.sort_unstable();
        neighbours.dedup();
        neighbours.len()
    }

    /// Index into `edges` of the edge from the end of `edge` back to its start, if any.
    pub fn reverse_edge(&self, edge: usize) -> Option<usize> {
        let e = &self.edges[edge];
        let start = self.node_index(e.end_id)?;
        self.outgoing_walkable(start)
            .into_iter()
            .find(|&r| self.edges[r].end_id == e.start_id)
    }

    pub fn edge_start(&self, edge: usize) -> usize {
        self.node_index(self.edges[edge].start_id).unwrap_or(0)
    }

    pub fn edge_end(&self, edge: usize) -> usize {
        self.node_index(self.edges[edge].end_id).unwrap_or(0)
    }

    /// Initial bearing of an edge in degrees, `None` for vertical moves.
    pub fn edge_bearing_deg(&self, edge: usize) -> Option<f64> {
        let pts = &self.edges[edge].points;
        let first = pts.first()?;
        let next = pts
            .iter()
            .find(|p| (p[0] - first[0]).hypot(p[1] - first[1]) > MIN_BEARING_LENGTH_M)?;
        Some(crate::geometry::bearing_deg(
            first[0], first[1], next[0], next[1],
        ))
    }

    /// The place best matching a name as read (names and aliases, fuzzily), with its score.
    pub fn find_place(&self, name: &str) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, p) in self.places.iter().enumerate() {
            let score = std::iter::once(&p.name)
                .chain(&p.aliases)
                .map(|n| place_name_similarity(name, n))
                .fold(0.0, f64::max);
            if score >= PLACE_MATCH_THRESHOLD && best.is_none_or(|(_, s)| score > s) {
                best = Some((i, score));
            }
        }
        best
    }

    /// The access nodes of `place` and of every place with the same name ("Toilets" on
    /// each floor): a sign or a visitor naming it means whichever is nearest.
    pub fn namesake_access_nodes(&self, place: usize) -> Vec<usize> {
        let Some(wanted) = self.places.get(place) else {
            return Vec::new();
        };
        let name = crate::cue::normalize_place_name(&wanted.name);
        let mut nodes: Vec<usize> = self
            .places
            .iter()
            .filter(|p| crate::cue::normalize_place_name(&p.name) == name)
            .flat_map(|p| p.access_nodes.iter().copied())
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    }

    /// The route node nearest a sign: where its cues are meant to be applied.
    pub fn sign_anchor_node(&self, sign: &SignFeature) -> Option<usize> {
        self.nearest_route_node(sign.x_m, sign.y_m, sign.level)
    }

    /// Largest weakly connected set of route nodes, as a membership mask.
    /// The route nodes reachable from the largest strongly connected part of the graph,
    /// and those from which it can be reached: a place outside either is cut off by
    /// one-way edges (into it or out of it).
    pub fn main_way_both_directions(&self) -> (Vec<bool>, Vec<bool>) {
        let n = self.nodes.len();
        let parts = petgraph::algo::tarjan_scc(&self.graph);
        let Some(core) = parts.iter().max_by_key(|p| p.len()) else {
            return (vec![false; n], vec![false; n]);
        };
        let mut sets = Vec::new();
        for direction in [GraphDirection::Outgoing, GraphDirection::Incoming] {
            let mut seen = vec![false; n];
            let mut stack: Vec<NodeIndex> = core.clone();
            for v in &stack {
                seen[v.index()] = true;
            }
            while let Some(v) = stack.pop() {
                for w in self.graph.neighbors_directed(v, direction) {
                    if !seen[w.index()] {
                        seen[w.index()] = true;
                        stack.push(w);
                    }
                }
            }
            sets.push(seen);
        }
        let back = sets.pop().unwrap_or_default();
        let reach = sets.pop().unwrap_or_default();
        (reach, back)
    }

    pub fn main_component(&self) -> Vec<bool> {
        let mut component = vec![usize::MAX; self.nodes.len()];
        let mut sizes = Vec::new();
        for start in 0..self.nodes.len() {
            if component[start] != usize::MAX || !self.is_route_node(start) {
                continue;
            }
            let id = sizes.len();
            let mut stack = vec![start];
            component[start] = id;
            let mut size = 0;
            while let Some(n) = stack.pop() {
                size += 1;
                for m in self.graph.neighbors_undirected(NodeIndex::new(n)) {
                    if component[m.index()] == usize::MAX {
                        component[m.index()] = id;
                        stack.push(m.index());
                    }
                }
            }
            sizes.push(size);
        }
        let main = sizes
            .iter()
            .enumerate()
            .max_by_key(|(i, s)| (**s, std::cmp::Reverse(*i)))
            .map(|(i, _)| i);
        component.iter().map(|c| Some(*c) == main).collect()
    }
}
