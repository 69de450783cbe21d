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
//! One seeded pass builds a level's corridors, halls, doors and shafts on the state of
//! `generate::builder` (which also writes the file); the options are `generate::options`.

use super::signage::{add_signs_to_geojson, generate_signs, SignageOptions};
use super::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

mod builder;
mod options;
mod room_numbers;
use builder::{door_on_line, to_geojson, Builder};
pub use options::*;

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
