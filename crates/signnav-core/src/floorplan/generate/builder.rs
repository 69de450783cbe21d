//! The builder one seeded pass of `generate` works on: the nodes and corridors of every
//! level so far, the place names used, the cells that keep a spur's clearance check
//! local, and the building written out as the floor-plan GeoJSON of docs/FORMATS.md.

use super::GenerateOptions;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

/// A node being built: position, level, and the place it is (if any).
#[derive(Clone, Debug)]
pub(super) struct Node {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) level: i64,
    pub(super) place: Option<(String, Option<&'static str>)>,
}

/// An undirected corridor being built; `one_way` keeps only `a -> b`.
#[derive(Clone, Debug)]
pub(super) struct Corridor {
    pub(super) a: usize,
    pub(super) b: usize,
    pub(super) one_way: bool,
    pub(super) cost_m: Option<f64>,
}

pub(super) struct Builder {
    pub(super) rng: ChaCha8Rng,
    pub(super) nodes: Vec<Node>,
    pub(super) corridors: Vec<Corridor>,
    /// Corridor indices at each node, for free-direction tests.
    pub(super) at: Vec<Vec<usize>>,
    pub(super) names: std::collections::BTreeSet<String>,
    /// Junctions cut off from their level's main part by thinning: left out of the file.
    pub(super) dropped: std::collections::BTreeSet<usize>,
    /// Corridors and nodes by (level, cell), so a spur's clearance is checked against its
    /// neighbourhood only (5,000-junction buildings).
    pub(super) corridor_cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>>,
    pub(super) node_cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>>,
}

/// Cell size of the clearance index: longer than any spur.
const CELL_M: f64 = 16.0;

fn cell_of(x: f64, y: f64) -> (i64, i64) {
    ((x / CELL_M).floor() as i64, (y / CELL_M).floor() as i64)
}

impl Builder {
    pub(super) fn add_node(&mut self, x: f64, y: f64, level: i64) -> usize {
        self.nodes.push(Node {
            x,
            y,
            level,
            place: None,
        });
        self.at.push(Vec::new());
        let (cx, cy) = cell_of(x, y);
        self.node_cells
            .entry((level, cx, cy))
            .or_default()
            .push(self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// Indices in the cells a box `[x0, y0, x1, y1]` on `level` touches.
    pub(super) fn in_cells(
        cells: &std::collections::HashMap<(i64, i64, i64), Vec<usize>>,
        level: i64,
        b: [f64; 4],
    ) -> Vec<usize> {
        let (c0, r0) = cell_of(b[0], b[1]);
        let (c1, r1) = cell_of(b[2], b[3]);
        let mut out = Vec::new();
        for c in c0..=c1 {
            for r in r0..=r1 {
                if let Some(v) = cells.get(&(level, c, r)) {
                    out.extend_from_slice(v);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    pub(super) fn connect(&mut self, a: usize, b: usize) -> usize {
        self.corridors.push(Corridor {
            a,
            b,
            one_way: false,
            cost_m: None,
        });
        let c = self.corridors.len() - 1;
        self.at[a].push(c);
        self.at[b].push(c);
        let (p, q) = (&self.nodes[a], &self.nodes[b]);
        if p.level == q.level {
            let (c0, r0) = cell_of(p.x.min(q.x), p.y.min(q.y));
            let (c1, r1) = cell_of(p.x.max(q.x), p.y.max(q.y));
            let level = p.level;
            for x in c0..=c1 {
                for y in r0..=r1 {
                    self.corridor_cells
                        .entry((level, x, y))
                        .or_default()
                        .push(c);
                }
            }
        }
        c
    }

    pub(super) fn bearing(&self, from: usize, to: usize) -> f64 {
        let (p, q) = (&self.nodes[from], &self.nodes[to]);
        (q.y - p.y).atan2(q.x - p.x).to_degrees()
    }

    /// Bearings of the corridors at `node`.
    pub(super) fn bearings_at(&self, node: usize) -> Vec<f64> {
        self.at[node]
            .iter()
            .map(|&c| {
                let k = &self.corridors[c];
                let other = if k.a == node { k.b } else { k.a };
                self.bearing(node, other)
            })
            .filter(|b| b.is_finite())
            .collect()
    }

    /// Whether a spur from `node` at `bearing_deg`, `length_m` long, keeps clear of the
    /// level's other corridors and of its other ways.
    pub(super) fn spur_is_clear(&self, node: usize, bearing_deg: f64, length_m: f64) -> bool {
        let n = &self.nodes[node];
        if self
            .bearings_at(node)
            .iter()
            .any(|&b| crate::geometry::bearing_difference_deg(b, bearing_deg) < 40.0)
        {
            return false;
        }
        let r = bearing_deg.to_radians();
        let end = [n.x + length_m * r.cos(), n.y + length_m * r.sin()];
        // A little past the end too, so two spurs never meet head on.
        let reach = [
            n.x + 1.6 * length_m * r.cos(),
            n.y + 1.6 * length_m * r.sin(),
        ];
        let start = [n.x + 0.5 * r.cos(), n.y + 0.5 * r.sin()];
        let area = [
            start[0].min(reach[0]) - length_m,
            start[1].min(reach[1]) - length_m,
            start[0].max(reach[0]) + length_m,
            start[1].max(reach[1]) + length_m,
        ];
        let corridors = Self::in_cells(&self.corridor_cells, n.level, area);
        let nodes = Self::in_cells(&self.node_cells, n.level, area);
        corridors.into_iter().all(|c| {
            let k = &self.corridors[c];
            let (p, q) = (&self.nodes[k.a], &self.nodes[k.b]);
            p.level != q.level
                || (p.x - q.x).hypot(p.y - q.y) < 1e-6
                || !crate::geometry::segments_cross(start, reach, [p.x, p.y], [q.x, q.y])
        }) && nodes.into_iter().all(|m| {
            let m = &self.nodes[m];
            (m.x - end[0]).hypot(m.y - end[1]) > 0.5 * length_m
        })
    }

    /// A spur from `node` in a clear direction (of 8 tried in random order).
    pub(super) fn spur(&mut self, node: usize, length_m: f64) -> Option<usize> {
        let mut dirs: Vec<f64> = (0..8).map(|k| -180.0 + 45.0 * k as f64).collect();
        dirs.shuffle(&mut self.rng);
        let bearing = dirs
            .into_iter()
            .find(|&b| self.spur_is_clear(node, b, length_m))?;
        let r = bearing.to_radians();
        let n = self.nodes[node].clone();
        let end = self.add_node(n.x + length_m * r.cos(), n.y + length_m * r.sin(), n.level);
        self.connect(node, end);
        Some(end)
    }

    pub(super) fn unique_name(&mut self, base: &str) -> String {
        if self.names.insert(base.to_string()) {
            return base.to_string();
        }
        (2..)
            .map(|k| format!("{base} {k}"))
            .find(|n| self.names.insert(n.clone()))
            .unwrap_or_else(|| base.to_string())
    }
}

/// A door on the line of a corridor leaving junction `j`: a place partway along it, on a
/// short spur of its own that leaves `j` at the corridor's bearing (the two ways out of
/// `j` look the same to a robot until it drives them).
pub(super) fn door_on_line(b: &mut Builder, j: usize) -> Option<usize> {
    let candidates: Vec<usize> = b.at[j]
        .iter()
        .copied()
        .filter(|&c| {
            let k = &b.corridors[c];
            let other = if k.a == j { k.b } else { k.a };
            let (p, q) = (&b.nodes[j], &b.nodes[other]);
            p.level == q.level && (p.x - q.x).hypot(p.y - q.y) >= 10.0
        })
        .collect();
    let &c = candidates.get(b.rng.random_range(0..candidates.len().max(1)))?;
    let k = b.corridors[c].clone();
    let other = if k.a == j { k.b } else { k.a };
    let (p, q) = (b.nodes[j].clone(), b.nodes[other].clone());
    let along = b.rng.random_range(0.3..0.6);
    let door = b.add_node(
        p.x + along * (q.x - p.x),
        p.y + along * (q.y - p.y),
        p.level,
    );
    b.connect(j, door);
    Some(door)
}

pub(super) fn to_geojson(b: &Builder, name: &str, options: &GenerateOptions) -> Value {
    let mut features = Vec::new();
    for (i, n) in b.nodes.iter().enumerate() {
        if b.dropped.contains(&i) {
            continue;
        }
        let mut metadata = json!({ "level": n.level });
        if let Some((place, category)) = &n.place {
            metadata["kind"] = json!("place");
            metadata["name"] = json!(place);
            if let Some(c) = category {
                metadata["category"] = json!(c);
            }
        }
        features.push(json!({
            "type": "Feature",
            "properties": { "id": i as i64 + 1, "frame": "map", "metadata": metadata },
            "geometry": { "type": "Point", "coordinates": [round_cm(n.x), round_cm(n.y)] }
        }));
    }
    let first_edge = (b.nodes.len() as i64 / 1000 + 1) * 1000;
    let mut id = first_edge;
    for k in &b.corridors {
        if b.dropped.contains(&k.a) || b.dropped.contains(&k.b) {
            continue;
        }
        let directions: &[(usize, usize)] = if k.one_way {
            &[(k.a, k.b)]
        } else {
            &[(k.a, k.b), (k.b, k.a)]
        };
        for &(s, e) in directions {
            let (p, q) = (&b.nodes[s], &b.nodes[e]);
            let mut properties = json!({
                "id": id,
                "startid": s as i64 + 1,
                "endid": e as i64 + 1,
                "metadata": { "type": "action" },
            });
            if let Some(cost) = k.cost_m {
                properties["cost"] = json!(cost);
            }
            features.push(json!({
                "type": "Feature",
                "properties": properties,
                "geometry": { "type": "MultiLineString", "coordinates": [[[round_cm(p.x), round_cm(p.y)], [round_cm(q.x), round_cm(q.y)]]] }
            }));
            id += 1;
        }
    }
    json!({
        "type": "FeatureCollection",
        "name": name,
        "generator": { "command": "signnav map generate", "options": options },
        "features": features,
    })
}

fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}
