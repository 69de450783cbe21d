//! The route network an import builds before it is written as a floor plan: vertices on
//! floors, links between them (walkable segments, a place's link to its doors, lift and
//! stairs rides), a grid index to join doors and ways to the nearest walkable segment, and
//! the writer that merges chains of plain vertices into polyline edges.

use super::centreline::closest_on_segment;
use serde_json::{json, Value};
use std::collections::HashMap;

#[derive(Clone, Debug)]
pub struct Vertex {
    pub xy: [f64; 2],
    pub level: i64,
    /// Kept as a node of its own when written (a door, a place, a lift), not merged into
    /// a polyline.
    pub keep: bool,
    /// `portal` for a door, else a junction.
    pub portal: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkKind {
    /// Walkable, on one floor. `skeleton` says it comes from a polygon's centre line.
    Walk { skeleton: bool },
    /// A room's place node to its door: not walkable (docs/FORMATS.md: portals).
    Portal,
    /// Between floors.
    Vertical,
}

#[derive(Clone, Debug)]
pub struct Link {
    pub a: usize,
    pub b: usize,
    pub kind: LinkKind,
    /// Travel cost where it is more than the length (lifts, stairs).
    pub cost_m: Option<f64>,
    /// Points between `a` and `b` (a flight of steps as mapped).
    pub via: Vec<[f64; 2]>,
    pub dead: bool,
}

/// A place to write: name, aliases, category, on a vertex.
#[derive(Clone, Debug)]
pub struct PlaceSpec {
    pub name: String,
    pub aliases: Vec<String>,
    pub category: String,
}

const CELL_M: f64 = 5.0;
/// A segment spanning more cells than this is kept on a list searched every time.
const MAX_CELLS_PER_LINK: i64 = 400;

#[derive(Default)]
pub struct Network {
    pub vertices: Vec<Vertex>,
    pub links: Vec<Link>,
    pub places: Vec<(usize, PlaceSpec)>,
    grid: HashMap<(i64, i64, i64), Vec<usize>>,
    long_links: Vec<usize>,
}

fn cell(v: f64) -> i64 {
    (v / CELL_M).floor().clamp(-1e12, 1e12) as i64
}

impl Network {
    pub fn add_vertex(&mut self, xy: [f64; 2], level: i64) -> usize {
        self.vertices.push(Vertex {
            xy,
            level,
            keep: false,
            portal: false,
        });
        self.vertices.len() - 1
    }

    pub fn add_link(&mut self, a: usize, b: usize, kind: LinkKind, cost_m: Option<f64>) -> usize {
        self.links.push(Link {
            a,
            b,
            kind,
            cost_m,
            via: Vec::new(),
            dead: false,
        });
        let id = self.links.len() - 1;
        if matches!(kind, LinkKind::Walk { .. }) && a != b {
            self.index(id);
        }
        id
    }

    fn index(&mut self, id: usize) {
        let link = &self.links[id];
        let (p, q) = (self.vertices[link.a].xy, self.vertices[link.b].xy);
        let level = self.vertices[link.a].level;
        let (x0, x1) = (cell(p[0].min(q[0])), cell(p[0].max(q[0])));
        let (y0, y1) = (cell(p[1].min(q[1])), cell(p[1].max(q[1])));
        if (x1 - x0 + 1).saturating_mul(y1 - y0 + 1) > MAX_CELLS_PER_LINK {
            self.long_links.push(id);
            return;
        }
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                self.grid.entry((level, cx, cy)).or_default().push(id);
            }
        }
    }

    /// The walkable segment on `level` nearest `p` within `max_m` (skeleton segments only
    /// when `skeleton_only`), as (link, nearest point, distance).
    pub fn nearest_walk(
        &self,
        level: i64,
        p: [f64; 2],
        max_m: f64,
        skeleton_only: bool,
    ) -> Option<(usize, [f64; 2], f64)> {
        let max_m = max_m.clamp(0.0, 500.0);
        let (x0, x1) = (cell(p[0] - max_m), cell(p[0] + max_m));
        let (y0, y1) = (cell(p[1] - max_m), cell(p[1] + max_m));
        let mut best: Option<(usize, [f64; 2], f64)> = None;
        let mut consider = |id: usize| {
            let link = &self.links[id];
            if link.dead || self.vertices[link.a].level != level {
                return;
            }
            let LinkKind::Walk { skeleton } = link.kind else {
                return;
            };
            if skeleton_only && !skeleton {
                return;
            }
            let (q, _) = closest_on_segment(p, self.vertices[link.a].xy, self.vertices[link.b].xy);
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d <= max_m && best.is_none_or(|(_, _, bd)| d < bd) {
                best = Some((id, q, d));
            }
        };
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                if let Some(ids) = self.grid.get(&(level, cx, cy)) {
                    ids.iter().for_each(|&id| consider(id));
                }
            }
        }
        self.long_links.iter().for_each(|&id| consider(id));
        best
    }

    /// A vertex on the walkable network of `level` nearest `p` within `max_m`: an end of
    /// the nearest segment when the nearest point is within 0.3 m of it, else a new vertex
    /// splitting the segment there.
    pub fn attach(
        &mut self,
        level: i64,
        p: [f64; 2],
        max_m: f64,
        skeleton_only: bool,
    ) -> Option<usize> {
        let (id, q, _) = self.nearest_walk(level, p, max_m, skeleton_only)?;
        let link = self.links[id].clone();
        for end in [link.a, link.b] {
            let e = self.vertices[end].xy;
            if (e[0] - q[0]).hypot(e[1] - q[1]) <= 0.3 {
                return Some(end);
            }
        }
        let v = self.add_vertex(q, level);
        self.links[id].dead = true;
        self.add_link(link.a, v, link.kind, None);
        self.add_link(v, link.b, link.kind, None);
        Some(v)
    }

    /// Links `from` to the network of `level` within `max_m` by a walkable link (or makes
    /// it the network's own vertex when it stands on it). Whether it was joined.
    pub fn join(&mut self, from: usize, max_m: f64, skeleton_only: bool) -> bool {
        let (level, p) = (self.vertices[from].level, self.vertices[from].xy);
        match self.attach(level, p, max_m, skeleton_only) {
            Some(v) if v == from => true,
            Some(v) => {
                // A door standing on the corridor's line still gets a link that costs
                // something: a walkable edge of cost 0 makes path lengths wrong.
                let q = self.vertices[v].xy;
                let length = (q[0] - p[0]).hypot(q[1] - p[1]);
                let cost = (length < 0.05).then_some(0.05);
                self.add_link(from, v, LinkKind::Walk { skeleton: false }, cost);
                true
            }
            None => false,
        }
    }

    /// Merges vertices joined by walkable links shorter than `min_m` (on one floor), so no
    /// two route nodes stand closer than a robot can tell junctions apart: a door beside a
    /// corridor's bend is the bend. Two places are never merged; a merged vertex keeps the
    /// position of its place, door or kept vertex. Parallel links left by a merge go.
    pub fn contract_short_links(&mut self, min_m: f64) {
        let n = self.vertices.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(parent: &mut [usize], mut v: usize) -> usize {
            while parent[v] != v {
                parent[v] = parent[parent[v]];
                v = parent[v];
            }
            v
        }
        let mut has_place = vec![false; n];
        for (v, _) in &self.places {
            has_place[*v] = true;
        }
        let length = |net: &Network, a: usize, b: usize| {
            let (p, q) = (net.vertices[a].xy, net.vertices[b].xy);
            (q[0] - p[0]).hypot(q[1] - p[1])
        };
        let mut short: Vec<(f64, usize)> = self
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| !l.dead && matches!(l.kind, LinkKind::Walk { .. }) && l.a != l.b)
            .map(|(i, l)| (length(self, l.a, l.b), i))
            .filter(|(d, _)| *d < min_m)
            .collect();
        short.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, i) in short {
            let (a, b) = (self.links[i].a, self.links[i].b);
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra == rb || (has_place[ra] && has_place[rb]) || length(self, ra, rb) >= min_m {
                continue;
            }
            let rank =
                |v: &Vertex, place: bool| (place as u8) * 4 + (v.keep as u8) * 2 + v.portal as u8;
            let (keep, gone) = if rank(&self.vertices[rb], has_place[rb])
                > rank(&self.vertices[ra], has_place[ra])
            {
                (rb, ra)
            } else {
                (ra, rb)
            };
            parent[gone] = keep;
            has_place[keep] |= has_place[gone];
            let (k, p) = (self.vertices[gone].keep, self.vertices[gone].portal);
            self.vertices[keep].keep |= k;
            self.vertices[keep].portal |= p;
        }
        let mut seen: std::collections::HashSet<(usize, usize, bool)> = Default::default();
        for l in &mut self.links {
            if l.dead {
                continue;
            }
            l.a = find(&mut parent, l.a);
            l.b = find(&mut parent, l.b);
            let walk = matches!(l.kind, LinkKind::Walk { .. });
            if l.a == l.b || (walk && !seen.insert((l.a.min(l.b), l.a.max(l.b), true))) {
                l.dead = true;
            }
        }
        for (v, _) in &mut self.places {
            *v = find(&mut parent, *v);
        }
    }

    /// Where two walkable links leave a vertex within `min_deg` of each other (a robot
    /// sees one opening there, the plan would have two ways), the longer is rerouted to
    /// start at the shorter's far end: v-a and v-b become v-a and a-b. Bounded passes.
    pub fn separate_close_ways(&mut self, min_deg: f64) {
        for _ in 0..8 {
            let mut at: Vec<Vec<usize>> = vec![Vec::new(); self.vertices.len()];
            for (i, l) in self.links.iter().enumerate() {
                if !l.dead && matches!(l.kind, LinkKind::Walk { .. }) && l.a != l.b {
                    at[l.a].push(i);
                    at[l.b].push(i);
                }
            }
            let mut changed = false;
            let mut touched = vec![false; self.vertices.len()];
            for v in 0..self.vertices.len() {
                if touched[v] || at[v].len() < 2 {
                    continue;
                }
                let far = |net: &Network, i: usize| {
                    let l = &net.links[i];
                    if l.a == v {
                        l.b
                    } else {
                        l.a
                    }
                };
                let bearing = |net: &Network, w: usize| {
                    let (p, q) = (net.vertices[v].xy, net.vertices[w].xy);
                    (q[1] - p[1]).atan2(q[0] - p[0]).to_degrees()
                };
                let length = |net: &Network, w: usize| {
                    let (p, q) = (net.vertices[v].xy, net.vertices[w].xy);
                    (q[0] - p[0]).hypot(q[1] - p[1])
                };
                'pairs: for (x, &i) in at[v].iter().enumerate() {
                    for &j in &at[v][x + 1..] {
                        let (a, b) = (far(self, i), far(self, j));
                        if a == b || touched[a] || touched[b] {
                            continue;
                        }
                        let diff = (bearing(self, a) - bearing(self, b)).rem_euclid(360.0);
                        if diff.min(360.0 - diff) >= min_deg {
                            continue;
                        }
                        let (near, far_link, far_end) = if length(self, a) <= length(self, b) {
                            (a, j, b)
                        } else {
                            (b, i, a)
                        };
                        self.links[far_link].dead = true;
                        let kind = self.links[far_link].kind;
                        self.add_link(near, far_end, kind, None);
                        touched[v] = true;
                        touched[near] = true;
                        touched[far_end] = true;
                        changed = true;
                        break 'pairs;
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// Walkable links at each vertex (live ones).
    pub fn walk_degree(&self) -> Vec<usize> {
        let mut degree = vec![0; self.vertices.len()];
        for l in self.links.iter().filter(|l| !l.dead) {
            if matches!(l.kind, LinkKind::Walk { .. }) && l.a != l.b {
                degree[l.a] += 1;
                degree[l.b] += 1;
            }
        }
        degree
    }

    /// The floor plan (docs/FORMATS.md section 2): every kept vertex and junction a node,
    /// every chain of plain vertices one two-way edge with its polyline.
    pub fn to_geojson(&self, name: &str, metadata: Value) -> Value {
        let mut incident: Vec<Vec<usize>> = vec![Vec::new(); self.vertices.len()];
        for (i, l) in self.links.iter().enumerate() {
            if !l.dead && l.a != l.b {
                incident[l.a].push(i);
                incident[l.b].push(i);
            }
        }
        let mut place_at: HashMap<usize, &PlaceSpec> = HashMap::new();
        for (v, spec) in &self.places {
            place_at.entry(*v).or_insert(spec);
        }
        let plain = |v: usize| {
            !self.vertices[v].keep
                && !place_at.contains_key(&v)
                && incident[v].len() == 2
                && incident[v]
                    .iter()
                    .all(|&l| matches!(self.links[l].kind, LinkKind::Walk { .. }))
        };
        let mut node_id: HashMap<usize, i64> = HashMap::new();
        let mut features = Vec::new();
        for (v, vertex) in self.vertices.iter().enumerate() {
            if incident[v].is_empty() || plain(v) {
                continue;
            }
            let id = node_id.len() as i64 + 1;
            node_id.insert(v, id);
            let mut metadata = json!({ "level": vertex.level });
            if let Some(spec) = place_at.get(&v) {
                metadata["kind"] = json!("place");
                metadata["name"] = json!(spec.name);
                if !spec.aliases.is_empty() {
                    metadata["aliases"] = json!(spec.aliases);
                }
                metadata["category"] = json!(spec.category);
            } else if vertex.portal {
                metadata["kind"] = json!("portal");
            }
            features.push(json!({
                "type": "Feature",
                "properties": { "id": id, "frame": "map", "metadata": metadata },
                "geometry": { "type": "Point", "coordinates": [round_cm(vertex.xy[0]), round_cm(vertex.xy[1])] },
            }));
        }
        let mut edge_id = (node_id.len() as i64 / 1000 + 1) * 1000;
        let mut used = vec![false; self.links.len()];
        let mut write = |features: &mut Vec<Value>,
                         from: usize,
                         to: usize,
                         points: Vec<[f64; 2]>,
                         kind: LinkKind,
                         cost: Option<f64>| {
            let (Some(&s), Some(&e)) = (node_id.get(&from), node_id.get(&to)) else {
                return;
            };
            let mut reversed = points.clone();
            reversed.reverse();
            for (start, end, line) in [(s, e, points), (e, s, reversed)] {
                let mut properties = json!({
                    "id": edge_id,
                    "startid": start,
                    "endid": end,
                    "metadata": { "type": if kind == LinkKind::Portal { "virtual" } else { "action" } },
                });
                if let Some(c) = cost {
                    properties["cost"] = json!(round_cm(c));
                }
                let line: Vec<Value> = line
                    .iter()
                    .map(|p| json!([round_cm(p[0]), round_cm(p[1])]))
                    .collect();
                features.push(json!({
                    "type": "Feature",
                    "properties": properties,
                    "geometry": { "type": "MultiLineString", "coordinates": [line] },
                }));
                edge_id += 1;
            }
        };
        for (i, l) in self.links.iter().enumerate() {
            if l.dead || used[i] || l.a == l.b {
                continue;
            }
            let starts_at_node = node_id.contains_key(&l.a);
            let ends_at_node = node_id.contains_key(&l.b);
            if !starts_at_node && !ends_at_node {
                continue; // inside a chain: written from the chain's end
            }
            let (from, mut here) = if starts_at_node {
                (l.a, l.b)
            } else {
                (l.b, l.a)
            };
            used[i] = true;
            let mut points = vec![self.vertices[from].xy];
            if from == l.a {
                points.extend(l.via.iter().copied());
            } else {
                points.extend(l.via.iter().rev().copied());
            }
            let mut last = i;
            let mut steps = 0;
            while !node_id.contains_key(&here) && steps <= self.links.len() {
                steps += 1;
                points.push(self.vertices[here].xy);
                let Some(&next) = incident[here].iter().find(|&&k| k != last && !used[k]) else {
                    break;
                };
                used[next] = true;
                let n = &self.links[next];
                here = if n.a == here { n.b } else { n.a };
                last = next;
            }
            points.push(self.vertices[here].xy);
            write(&mut features, from, here, points, l.kind, l.cost_m);
        }
        let mut root = json!({
            "type": "FeatureCollection",
            "name": name,
            "features": features,
        });
        if let (Some(obj), Value::Object(extra)) = (root.as_object_mut(), metadata) {
            for (k, v) in extra {
                obj.insert(k, v);
            }
        }
        root
    }
}

fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attaching_splits_the_nearest_segment_and_chains_become_one_edge() {
        let mut net = Network::default();
        let a = net.add_vertex([0.0, 0.0], 0);
        let b = net.add_vertex([10.0, 0.0], 0);
        let c = net.add_vertex([20.0, 0.0], 0);
        net.add_link(a, b, LinkKind::Walk { skeleton: true }, None);
        net.add_link(b, c, LinkKind::Walk { skeleton: true }, None);
        // A door 1 m off the corridor at x = 4.
        let door = net.add_vertex([4.0, 1.0], 0);
        net.vertices[door].keep = true;
        assert!(net.join(door, 3.0, true));
        // Too far, and another floor: not joined.
        let far = net.add_vertex([4.0, 9.0], 0);
        assert!(!net.join(far, 3.0, true));
        let upstairs = net.add_vertex([4.0, 1.0], 1);
        assert!(!net.join(upstairs, 3.0, true));
        let json = net.to_geojson("t", json!({}));
        let features = json["features"].as_array().unwrap();
        let points = features
            .iter()
            .filter(|f| f["geometry"]["type"] == "Point")
            .count();
        // a, c, the door and the junction under it; b is a plain link inside a chain.
        assert_eq!(points, 4);
        let edges = features.len() - points;
        assert_eq!(edges, 6, "three two-way edges");
        let plan = signnav_core::floorplan::parse_floor_plan(&json.to_string(), "t").unwrap();
        // No place was added: that is the one warning.
        assert!(
            plan.warnings
                .iter()
                .all(|w| w.message.starts_with("no named place")),
            "{:?}",
            plan.warnings
        );
    }
}
