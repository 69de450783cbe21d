//! `signnav map generate`: seeded procedural buildings in the docs/FORMATS.md floor-plan layout,
//! for benchmarks on buildings nobody tuned for.
//!
//! A building is one corridor network per level over the same footprint: junctions on a
//! grid with uneven spacing (or jittered and thinned, for irregular corridors), joined by a
//! random spanning tree of corridors plus a share of extra ones (loops), open halls (a hub
//! in the middle of a block with ways to its corners), dead-end spurs, and places: doors on
//! spurs off a junction, doors on a corridor's own line (two ways leave the junction at one
//! bearing), wards reachable only through their tower. Lifts and stairs join the levels;
//! "Toilets" and "Lift Lobby" repeat on every level, "Tower A"/"Tower B" and
//! "Exit 1"/"Exit 11" look alike, and a share of the loop corridors is one way. Boards
//! come from `map signage` on a share of the junctions. The same options and seed always
//! give the same file.
//!
//! Long because one seeded pass builds a level's corridors, halls, doors and shafts on
//! shared builder state, and its tests sit beside it; the options are `generate::options`.

use super::signage::{add_signs_to_geojson, generate_signs, SignageOptions};
use super::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

mod options;
mod room_numbers;
pub use options::*;

/// A node being built: position, level, and the place it is (if any).
#[derive(Clone, Debug)]
struct Node {
    x: f64,
    y: f64,
    level: i64,
    place: Option<(String, Option<&'static str>)>,
}

/// An undirected corridor being built; `one_way` keeps only `a -> b`.
#[derive(Clone, Debug)]
struct Corridor {
    a: usize,
    b: usize,
    one_way: bool,
    cost_m: Option<f64>,
}

struct Builder {
    rng: ChaCha8Rng,
    nodes: Vec<Node>,
    corridors: Vec<Corridor>,
    /// Corridor indices at each node, for free-direction tests.
    at: Vec<Vec<usize>>,
    names: std::collections::BTreeSet<String>,
    /// Junctions cut off from their level's main part by thinning: left out of the file.
    dropped: std::collections::BTreeSet<usize>,
    /// Corridors and nodes by (level, cell), so a spur's clearance is checked against its
    /// neighbourhood only (5,000-junction buildings).
    corridor_cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>>,
    node_cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>>,
}

/// Cell size of the clearance index: longer than any spur.
const CELL_M: f64 = 16.0;

fn cell_of(x: f64, y: f64) -> (i64, i64) {
    ((x / CELL_M).floor() as i64, (y / CELL_M).floor() as i64)
}

const SHOPS: &[&str] = &[
    "Pharmacy",
    "Bookshop",
    "Bakery",
    "Florist",
    "Optician",
    "Cafe",
    "Newsagent",
    "Electronics Store",
    "Food Court",
    "Supermarket",
    "Cinema",
    "Gift Shop",
    "Bank",
    "Post Office",
    "Radiology",
    "Kidney Unit",
    "Day Surgery",
    "Outpatient Clinic",
    "Physiotherapy",
    "Blood Tests",
    "Maternity",
    "Cardiology",
    "Oncology",
    "Library",
    "Lecture Theatre",
    "Canteen",
    "Gym",
    "Chapel",
    "Information Counter",
    "Security",
];

impl Builder {
    fn add_node(&mut self, x: f64, y: f64, level: i64) -> usize {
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
    fn in_cells(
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

    fn connect(&mut self, a: usize, b: usize) -> usize {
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

    fn bearing(&self, from: usize, to: usize) -> f64 {
        let (p, q) = (&self.nodes[from], &self.nodes[to]);
        (q.y - p.y).atan2(q.x - p.x).to_degrees()
    }

    /// Bearings of the corridors at `node`.
    fn bearings_at(&self, node: usize) -> Vec<f64> {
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
    fn spur_is_clear(&self, node: usize, bearing_deg: f64, length_m: f64) -> bool {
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
    fn spur(&mut self, node: usize, length_m: f64) -> Option<usize> {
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

    fn unique_name(&mut self, base: &str) -> String {
        if self.names.insert(base.to_string()) {
            return base.to_string();
        }
        (2..)
            .map(|k| format!("{base} {k}"))
            .find(|n| self.names.insert(n.clone()))
            .unwrap_or_else(|| base.to_string())
    }
}

/// Builds the building and its boards as a GeoJSON `FeatureCollection`.
pub fn generate(options: &GenerateOptions) -> Result<Value, GenerateError> {
    options.validate()?;
    let mut b = Builder {
        rng: ChaCha8Rng::seed_from_u64(options.seed),
        nodes: Vec::new(),
        corridors: Vec::new(),
        at: Vec::new(),
        names: Default::default(),
        dropped: Default::default(),
        corridor_cells: Default::default(),
        node_cells: Default::default(),
    };
    let per_level = options.junctions / options.levels;
    let cols = ((per_level as f64 * 1.5).sqrt().ceil() as usize).max(2);
    let rows = per_level.div_ceil(cols).max(2);
    // One footprint for every level: uneven corridor spacing, the same on each floor.
    let mut xs = vec![0.0];
    for _ in 1..cols {
        let step = b.rng.random_range(10.0..25.0);
        xs.push(xs.last().copied().unwrap_or(0.0) + step);
    }
    let mut ys = vec![0.0];
    for _ in 1..rows {
        let step = b.rng.random_range(10.0..25.0);
        ys.push(ys.last().copied().unwrap_or(0.0) + step);
    }
    let mut junctions_of_level: Vec<Vec<usize>> = Vec::new();
    for level in 0..options.levels as i64 {
        let first = b.nodes.len();
        let mut grid: Vec<Option<usize>> = vec![None; cols * rows];
        for r in 0..rows {
            for c in 0..cols {
                if r * cols + c >= per_level {
                    continue;
                }
                let (mut x, mut y) = (xs[c], ys[r]);
                if options.layout == Layout::Irregular {
                    if b.rng.random_bool(0.1) {
                        continue;
                    }
                    x += b.rng.random_range(-3.0..3.0);
                    y += b.rng.random_range(-3.0..3.0);
                }
                grid[r * cols + c] = Some(b.add_node(x, y, level));
            }
        }
        // Candidate corridors: grid neighbours, and for irregular layouts one diagonal
        // in some blocks (never both, so corridors never cross).
        let mut candidates: Vec<(usize, usize)> = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                let Some(here) = grid[r * cols + c] else {
                    continue;
                };
                if c + 1 < cols {
                    if let Some(n) = grid[r * cols + c + 1] {
                        candidates.push((here, n));
                    }
                }
                if r + 1 < rows {
                    if let Some(n) = grid[(r + 1) * cols + c] {
                        candidates.push((here, n));
                    }
                }
                if options.layout == Layout::Irregular
                    && c + 1 < cols
                    && r + 1 < rows
                    && b.rng.random_bool(0.15)
                {
                    if let Some(n) = grid[(r + 1) * cols + c + 1] {
                        candidates.push((here, n));
                    }
                }
            }
        }
        candidates.shuffle(&mut b.rng);
        // A random spanning tree (Kruskal), then a share of the rest as loops.
        let mut parent: Vec<usize> = (0..b.nodes.len()).collect();
        fn root(parent: &mut [usize], mut x: usize) -> usize {
            while parent[x] != x {
                parent[x] = parent[parent[x]];
                x = parent[x];
            }
            x
        }
        let mut loops = Vec::new();
        for (a, c) in candidates {
            let (ra, rc) = (root(&mut parent, a), root(&mut parent, c));
            if ra != rc {
                parent[ra] = rc;
                b.connect(a, c);
            } else if b.rng.random_bool(options.loops) {
                loops.push(b.connect(a, c));
            }
        }
        for c in loops {
            if b.rng.random_bool(options.one_way) {
                b.corridors[c].one_way = true;
            }
        }
        // Keep the largest connected part of the level (thinning can cut off corners).
        let level_nodes: Vec<usize> = (first..b.nodes.len()).collect();
        let mut size: std::collections::BTreeMap<usize, usize> = Default::default();
        for &n in &level_nodes {
            *size.entry(root(&mut parent, n)).or_default() += 1;
        }
        let biggest = size
            .iter()
            .max_by_key(|(r, s)| (**s, std::cmp::Reverse(**r)))
            .map(|(r, _)| *r);
        let (kept, dropped): (Vec<usize>, Vec<usize>) = level_nodes
            .into_iter()
            .partition(|&n| Some(root(&mut parent, n)) == biggest && !b.at[n].is_empty());
        b.dropped.extend(dropped);
        // Open halls: a hub in the middle of a block, with ways to its four corners.
        for _ in 0..options.halls_per_level {
            let r = b.rng.random_range(0..rows - 1);
            let c = b.rng.random_range(0..cols - 1);
            let corners = [
                grid[r * cols + c],
                grid[r * cols + c + 1],
                grid[(r + 1) * cols + c],
                grid[(r + 1) * cols + c + 1],
            ];
            let corners: Vec<usize> = corners
                .into_iter()
                .flatten()
                .filter(|n| kept.contains(n))
                .collect();
            if corners.len() < 3 {
                continue;
            }
            let (cx, cy) = (
                corners.iter().map(|&n| b.nodes[n].x).sum::<f64>() / corners.len() as f64,
                corners.iter().map(|&n| b.nodes[n].y).sum::<f64>() / corners.len() as f64,
            );
            // A block already crossed by a diagonal has no room for a hall.
            let crossed = b.corridors.iter().any(|k| {
                corners.contains(&k.a) && corners.contains(&k.b) && {
                    let (p, q) = (&b.nodes[k.a], &b.nodes[k.b]);
                    (p.x - q.x).abs() > 1.0 && (p.y - q.y).abs() > 1.0
                }
            });
            if crossed {
                continue;
            }
            let hub = b.add_node(cx, cy, level);
            for n in corners {
                b.connect(hub, n);
            }
        }
        junctions_of_level.push(kept);
    }
    let levels = junctions_of_level.clone();
    // Lifts and stairs: two shafts beside junctions standing at the same place on every
    // floor (the footprint is shared; irregular jitter differs, so the shaft has its own
    // node on each floor, a spur from the junction nearest the shaft).
    if options.levels > 1 {
        for (shaft, (category, name, cost)) in
            [("lift", "Lift Lobby", 15.0), ("stairs", "Stairs", 20.0)]
                .into_iter()
                .enumerate()
        {
            let (sx, sy) = (
                xs[(cols - 1) * (shaft + 1) / 3],
                ys[(rows - 1) * (shaft + 1) / 3],
            );
            let mut lobby_of_level = Vec::new();
            for (level, kept) in levels.iter().enumerate() {
                // The junction nearest the shaft with room for a lobby beside it.
                let mut near: Vec<usize> = kept.clone();
                near.sort_by(|&p, &q| {
                    let d = |n: usize| (b.nodes[n].x - sx).hypot(b.nodes[n].y - sy);
                    d(p).total_cmp(&d(q)).then(p.cmp(&q))
                });
                let Some(lobby) = near.into_iter().take(20).find_map(|j| b.spur(j, 4.0)) else {
                    break;
                };
                let label = if options.repeated_names {
                    name.to_string()
                } else {
                    format!("Level {level} {name}")
                };
                b.names.insert(label.clone());
                b.nodes[lobby].place = Some((label, Some(category)));
                lobby_of_level.push(lobby);
            }
            if lobby_of_level.len() == options.levels {
                for pair in lobby_of_level.windows(2) {
                    let c = b.connect(pair[0], pair[1]);
                    b.corridors[c].cost_m = Some(cost);
                }
            } else {
                // No room for the shaft on some floor: its lobbies stay plain places.
                for lobby in lobby_of_level {
                    if let Some((n, _)) = b.nodes[lobby].place.take() {
                        let unique = b.unique_name(&format!("{n} Area"));
                        b.nodes[lobby].place = Some((unique, None));
                    }
                }
            }
        }
    }
    // Dead ends, then places.
    for kept in &levels {
        for &j in kept {
            if b.rng.random_bool(options.dead_ends) {
                let length = b.rng.random_range(5.0..10.0);
                b.spur(j, length);
            }
        }
    }
    let mut shops: Vec<&str> = SHOPS.to_vec();
    shops.shuffle(&mut b.rng);
    let mut shop_names = shops.into_iter();
    let mut numbered = 1;
    let mut towers = 0u8;
    let mut exits = 0;
    for (level, kept) in levels.iter().enumerate() {
        if options.repeated_names || level == 0 {
            // Toilets on every floor, under one name when names repeat.
            let j = kept[b.rng.random_range(0..kept.len())];
            {
                if let Some(door) = b.spur(j, 4.0) {
                    let name = if options.repeated_names {
                        "Toilets".to_string()
                    } else {
                        b.unique_name("Toilets")
                    };
                    b.names.insert(name.clone());
                    b.nodes[door].place = Some((name, Some("toilet")));
                }
            }
        }
        let count = ((kept.len() as f64 * options.places_per_junction).round() as usize).max(2);
        for _ in 0..count {
            let j = kept[b.rng.random_range(0..kept.len())];
            let name = if options.near_names && b.rng.random_bool(0.25) {
                if b.rng.random_bool(0.5) && towers < 8 {
                    towers += 1;
                    (
                        format!("Tower {}", (b'A' + towers - 1) as char),
                        Some("building"),
                    )
                } else {
                    exits += 1;
                    let n = [1, 11, 2, 12, 3, 13, 21, 4][(exits - 1) % 8] + 100 * ((exits - 1) / 8);
                    (format!("Exit {n}"), Some("exit"))
                }
            } else if let Some(s) = shop_names.next() {
                (s.to_string(), None)
            } else {
                numbered += 1;
                (format!("Room {}{:02}", level, numbered), Some("room"))
            };
            let name = (b.unique_name(&name.0), name.1);
            let door = if b.rng.random_bool(options.doors_on_line) {
                door_on_line(&mut b, j)
            } else {
                let length = b.rng.random_range(3.0..6.0);
                b.spur(j, length)
            };
            let Some(door) = door else {
                b.names.remove(&name.0);
                continue;
            };
            let is_tower = name.0.starts_with("Tower ");
            b.nodes[door].place = Some(name.clone());
            if is_tower && options.nested_places {
                // A ward inside the tower: reached only through it.
                if let Some(ward) = b.spur(door, 5.0) {
                    let w = b.unique_name(&format!("Ward {}", numbered * 3 + level));
                    numbered += 1;
                    b.nodes[ward].place = Some((w, Some("room")));
                }
            }
        }
    }
    room_numbers::number_rooms_along_corridors(&mut b, &levels);
    let name = format!(
        "generated-{}-{}j-{}l",
        options.seed, options.junctions, options.levels
    );
    let graph = to_geojson(&b, &name, options);
    let plan = super::parse_floor_plan(&graph.to_string(), &name)
        .map_err(|e| GenerateError::Invalid(e.to_string()))?;
    let signs = generate_signs(
        &plan,
        &SignageOptions {
            junction_share: options.sign_density,
            salt: options.seed,
            department_boards: options.department_boards,
            zone_directories: options.zone_directories,
            ..SignageOptions::default()
        },
    );
    Ok(add_signs_to_geojson(&graph, &signs))
}

/// A door on the line of a corridor leaving junction `j`: a place partway along it, on a
/// short spur of its own that leaves `j` at the corridor's bearing (the two ways out of
/// `j` look the same to a robot until it drives them).
fn door_on_line(b: &mut Builder, j: usize) -> Option<usize> {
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

fn to_geojson(b: &Builder, name: &str, options: &GenerateOptions) -> Value {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn load(options: &GenerateOptions) -> FloorPlan {
        let json = generate(options).unwrap();
        parse_floor_plan(&json.to_string(), "generated").unwrap()
    }

    #[test]
    fn the_same_seed_gives_the_same_building_and_another_seed_another() {
        let a = generate(&GenerateOptions::default()).unwrap();
        let b = generate(&GenerateOptions::default()).unwrap();
        assert_eq!(a, b);
        let c = generate(&GenerateOptions {
            seed: 1,
            ..GenerateOptions::default()
        })
        .unwrap();
        assert_ne!(a, c);
    }

    #[test]
    fn every_place_is_reachable_and_every_generated_cue_agrees_with_the_graph() {
        for seed in 0..30 {
            let options = GenerateOptions::mixed(seed);
            let options = GenerateOptions {
                junctions: options.junctions.min(300),
                ..options
            };
            let plan = load(&options);
            // Repeated names ("Toilets" on each floor) are meant; nothing else is warned.
            let warnings: Vec<_> = plan
                .warnings
                .iter()
                .filter(|w| !w.message.contains("is used by"))
                .collect();
            assert!(
                warnings.is_empty(),
                "seed {seed} {options:?}: {:?}",
                &warnings[..warnings.len().min(5)]
            );
            assert!(plan.places.len() >= 2, "seed {seed}");
            assert!(
                !plan.signs.is_empty() || options.sign_density < 0.5,
                "seed {seed}"
            );
            let summary = crate::floorplan::check::summarize(&plan);
            assert!(summary.to_string().contains("signs"), "{summary}");
        }
    }

    #[test]
    fn features_appear_when_asked_for() {
        let plan = load(&GenerateOptions {
            junctions: 120,
            levels: 3,
            halls_per_level: 2,
            doors_on_line: 0.5,
            one_way: 0.5,
            loops: 0.6,
            ..GenerateOptions::default()
        });
        let levels: std::collections::BTreeSet<i64> = plan.nodes.iter().map(|n| n.level).collect();
        assert_eq!(levels.len(), 3);
        let toilets = plan.places.iter().filter(|p| p.name == "Toilets").count();
        assert_eq!(toilets, 3, "one per level under one name");
        assert!(plan.places.iter().any(|p| p.name == "Lift Lobby"));
        assert!(plan.places.iter().any(|p| p.name.starts_with("Tower ")));
        // Some edge has no reverse: a one-way corridor.
        let pairs: std::collections::BTreeSet<(i64, i64)> =
            plan.edges.iter().map(|e| (e.start_id, e.end_id)).collect();
        assert!(plan
            .edges
            .iter()
            .any(|e| !pairs.contains(&(e.end_id, e.start_id))));
        // Some junction has two ways out at one bearing (a door on a corridor's line).
        let same_bearing = plan.route_nodes().any(|n| {
            let b: Vec<f64> = plan
                .outgoing_walkable(n)
                .into_iter()
                .filter_map(|e| plan.edge_bearing_deg(e))
                .collect();
            b.iter().enumerate().any(|(i, x)| {
                b[i + 1..]
                    .iter()
                    .any(|y| crate::geometry::bearing_difference_deg(*x, *y) < 1.0)
            })
        });
        assert!(same_bearing);
    }

    #[test]
    fn large_buildings_build_and_bad_options_are_refused() {
        let plan = load(&GenerateOptions {
            junctions: 5_000,
            levels: 4,
            ..GenerateOptions::default()
        });
        assert!(
            plan.route_nodes().count() >= 4_500,
            "{}",
            plan.route_nodes().count()
        );
        for bad in [
            GenerateOptions {
                junctions: 2,
                ..GenerateOptions::default()
            },
            GenerateOptions {
                junctions: 50_000,
                ..GenerateOptions::default()
            },
            GenerateOptions {
                levels: 0,
                ..GenerateOptions::default()
            },
            GenerateOptions {
                loops: f64::NAN,
                ..GenerateOptions::default()
            },
            GenerateOptions {
                sign_density: 2.0,
                ..GenerateOptions::default()
            },
        ] {
            assert!(
                matches!(generate(&bad), Err(GenerateError::BadOption(_))),
                "{bad:?}"
            );
        }
    }
}
