//! Placing signs on a graph that has none (`signnav map signage`, `map generate`): at
//! every junction (walkable degree >= 3), one board per approach, facing the approaching
//! walker, listing places with the directions of their shortest paths.
//!
//! What a board lists follows how wayfinding is designed: **major destinations** (areas
//! such as wings, entrances, lifts and stairs, and toilets: [`Place::is_major_destination`])
//! are carried on every board within `major_distance_m` of them, nearest first, so a
//! visitor can follow them from decision point to decision point; **local places** (rooms)
//! fill the rest of the board, nearest first, up to `places_per_sign` lines. A board
//! keeps at least [`MIN_LOCAL_LINES`] lines for local places when there are any.

mod continuity;
mod directory;
mod lines;
mod nearby;
mod ranges;
mod zones;

use nearby::Nearby;

use super::*;
use crate::cue::{Cue, Direction, Directions, Label};
use crate::geometry::{bearing_deg, wrap_deg};
use serde_json::{json, Value};

/// How far (walking) a board lists rooms and departments by default
/// ([`SignageOptions::room_distance_m`]).
pub const ROOM_DISTANCE_M: f64 = 500.0;

#[derive(Clone, Debug)]
pub struct SignageOptions {
    /// Lines per board: major destinations first, then local places, each nearest first
    /// by walking distance.
    pub places_per_sign: usize,
    /// Places farther than this (walking) are not listed.
    pub max_distance_m: f64,
    /// Major destinations are listed on every board within this walking distance.
    pub major_distance_m: f64,
    /// Rooms and departments (by name or in a range of numbers) are listed only within
    /// this walking distance: a board names the wing of a far room, and signing a large
    /// building then costs what lies near each junction ([`nearby`]).
    pub room_distance_m: f64,
    /// Departments (named places that are not numbered rooms) are listed on boards
    /// within this walking distance ([`lines`]).
    pub department_distance_m: f64,
    /// How far past the junction the board stands, at most.
    pub offset_m: f64,
    /// Share of the junctions that get boards (1: all), picked by a hash of the
    /// junction's id and `salt`, so the same salt signs the same junctions.
    pub junction_share: f64,
    pub salt: u64,
    /// Rooms that lie down one way in a run of numbers are listed as one range line
    /// ("Rooms 101 to 108", [`ranges`]) before rooms are listed by name.
    pub room_ranges: bool,
    /// Lines of a board at a lift or stairs landing: the other levels' places (up or
    /// down) first, then this level's ([`directory`]).
    pub directory_lines: usize,
    /// A place listed on a board is listed on every signed junction after it on the way
    /// there ([`continuity`]), up to `directory_lines` lines a board.
    pub continuity: bool,
    /// Every department carries its name over its door ([`Place::is_department`]), as
    /// areas carry theirs ([`name_boards`]).
    pub department_boards: bool,
    /// The decision point where each wing, entrance or other area is entered is always
    /// signed and lists the places of its zone first ([`zones`]).
    pub zone_directories: bool,
}

impl Default for SignageOptions {
    fn default() -> Self {
        SignageOptions {
            places_per_sign: 8,
            max_distance_m: 2000.0,
            major_distance_m: 2000.0,
            room_distance_m: ROOM_DISTANCE_M,
            department_distance_m: 150.0,
            offset_m: 1.5,
            junction_share: 1.0,
            salt: 0,
            room_ranges: true,
            directory_lines: 16,
            continuity: true,
            department_boards: true,
            zone_directories: true,
        }
    }
}

/// A generated board.
#[derive(Clone, Debug)]
pub struct GeneratedSign {
    pub junction_id: i64,
    pub x_m: f64,
    pub y_m: f64,
    pub level: i64,
    pub facing_deg: f64,
    pub cues: Vec<Cue>,
}

pub fn generate_signs(plan: &FloorPlan, options: &SignageOptions) -> Vec<GeneratedSign> {
    generate_signs_with_progress(plan, options, &mut |_, _| {})
}

/// What every junction's boards look up about the places, worked out once per plan (a
/// building of thousands of junctions parsed each room's name at every one of them).
pub(super) struct PlaceFacts {
    /// Each place's name as boards compare names.
    normalized: Vec<String>,
    /// Each place's name as a range prints it (noun, token, number), if it is one.
    pub(super) printed: Vec<Option<(String, String, crate::room_range::RoomNumber)>>,
    /// Each numbered room's run group and its rank there ([`ranges`]); `None` for other
    /// places and for a number printed twice in a group after its first room.
    pub(super) room_rank: Vec<Option<(usize, usize)>>,
    /// Each run group's noun ("Room").
    pub(super) group_nouns: Vec<String>,
}

impl PlaceFacts {
    fn of(plan: &FloorPlan) -> Self {
        let printed: Vec<_> = plan
            .places
            .iter()
            .map(|p| ranges::printed(&p.name))
            .collect();
        let (room_rank, group_nouns) = ranges::room_ranks(plan, &printed);
        PlaceFacts {
            normalized: plan.places.iter().map(|p| normalize(&p.name)).collect(),
            printed,
            room_rank,
            group_nouns,
        }
    }
}

/// [`generate_signs`], calling `progress(done, of)` as the junctions are worked through.
pub fn generate_signs_with_progress(
    plan: &FloorPlan,
    options: &SignageOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Vec<GeneratedSign> {
    let facts = PlaceFacts::of(plan);
    // The decision points, with whether each is a landing.
    let decision_points: Vec<(usize, bool)> = plan
        .route_nodes()
        .filter_map(|junction| {
            let j = &plan.nodes[junction];
            // A lift or stairs landing is a decision point too (up, down or along): its
            // boards are the levels' directory (`directory`).
            let vertical = plan
                .outgoing_walkable(junction)
                .into_iter()
                .any(|e| plan.nodes[plan.edge_end(e)].level != j.level);
            (plan.walkable_degree(junction) >= 3 || vertical).then_some((junction, vertical))
        })
        .collect();
    let of = plan.places.len() + decision_points.len();
    let nearby = Nearby::of(plan, options, &mut |done, _| progress(done, of));
    // The hubs of the building's parts and their zones (`zones`).
    let zones = if options.zone_directories {
        let plain: Vec<usize> = decision_points
            .iter()
            .filter(|&&(_, vertical)| !vertical)
            .map(|&(j, _)| j)
            .collect();
        zones::zones(plan, &plain, &nearby)
    } else {
        Default::default()
    };
    // Landings and hubs are always signed (a building signs its lifts and stairs lobbies
    // and the ways into its wings); the density option thins the other decision points.
    let junctions: Vec<(usize, bool)> = decision_points
        .into_iter()
        .filter(|&(junction, vertical)| {
            vertical
                || zones.contains_key(&junction)
                || options.junction_share >= 1.0
                || unit_hash(plan.nodes[junction].id, options.salt) < options.junction_share
        })
        .collect();
    let mut all_listed: Vec<Vec<Line>> = Vec::with_capacity(junctions.len());
    for (done, &(junction, vertical)) in junctions.iter().enumerate() {
        progress(plan.places.len() + done, of);
        let j = &plan.nodes[junction];
        let mut by_distance: Vec<(f64, usize)> = nearby
            .in_reach(junction)
            .filter(|&(d, _)| d.is_finite() && d <= options.max_distance_m)
            .collect();
        by_distance.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // Each name once: the nearest place of it.
        let mut seen_names = std::collections::BTreeSet::new();
        by_distance.retain(|&(_, p)| seen_names.insert(facts.normalized[p].as_str()));
        if !vertical {
            // Another level's lifts and stairs are reached by this level's (a name's nearest
            // place is the one a cue means: on another level it is left off): a board away
            // from a landing names those only (the landings' directories name the rest).
            by_distance.retain(|&(_, p)| {
                !is_landing(&plan.places[p]) || plan.nodes[plan.places[p].node].level == j.level
            });
        }
        all_listed.push(if vertical {
            directory::lines(plan, junction, &by_distance, (&nearby, &facts), options)
        } else {
            let own = lines::select(
                plan,
                junction,
                &by_distance,
                (&nearby, &facts),
                options,
                options.places_per_sign,
            );
            match zones.get(&junction) {
                Some(zone) => zones::hub_lines(
                    plan,
                    junction,
                    zone,
                    own,
                    (&nearby, &facts),
                    options.directory_lines.max(options.places_per_sign),
                ),
                None => own,
            }
        });
    }
    let signed: Vec<usize> = junctions.iter().map(|&(j, _)| j).collect();
    if options.continuity {
        let max_lines = options.places_per_sign.max(options.directory_lines);
        continuity::carry_on(plan, &signed, &mut all_listed, (&nearby, &facts), max_lines);
    }
    let mut signs = Vec::new();
    for (&(junction, vertical), listed) in junctions.iter().zip(&all_listed) {
        let j = &plan.nodes[junction];
        if listed.is_empty() {
            continue;
        }
        let mut approaches = approaches(plan, junction);
        if vertical {
            // Walkers read a landing's board on their way to the lift, not out of it.
            approaches.retain(|&from| plan.nodes[from].level == j.level);
        }
        let shortest_edge = plan
            .outgoing_walkable(junction)
            .iter()
            .map(|&e| plan.edges[e].cost_m)
            .fold(f64::INFINITY, f64::min);
        // Keep the junction the nearest route node to its boards: that is where their cues apply.
        let nearest_other = plan
            .nearest_other_route_node(junction)
            .map_or(f64::INFINITY, |n| {
                (plan.nodes[n].x_m - j.x_m).hypot(plan.nodes[n].y_m - j.y_m)
            });
        let offset = options
            .offset_m
            .min(0.3 * shortest_edge)
            .min(0.45 * nearest_other)
            .max(0.01);
        // The cues of a board read by a walker heading `heading_deg` at the junction.
        let cues_for = |heading_deg: f64| -> Vec<Cue> {
            listed
                .iter()
                .filter_map(|line| {
                    // A range points the way to its nearest room (all lie down one way).
                    let (p, text) = match line {
                        Line::Place(p) => (*p, None),
                        Line::Range(r) => (r.nearest, Some(r.text.clone())),
                    };
                    let field = &nearby.field(p);
                    let direction = if nearby.distance_m(p, junction) == 0.0 {
                        Direction::Locational
                    } else {
                        match plan.first_level_change(junction, field) {
                            up if up > 0 => Direction::Up,
                            down if down < 0 => Direction::Down,
                            _ => {
                                let b = plan.path_bearing_deg(junction, field)?;
                                Direction::from_offset_deg(b - heading_deg)
                            }
                        }
                    };
                    let place = &plan.places[p];
                    let label = match place.category.as_deref() {
                        _ if text.is_some() => Label::Text,
                        Some("toilet" | "lift" | "stairs" | "exit" | "taxi") => Label::Symbol,
                        _ => Label::Text,
                    };
                    Some(Cue {
                        place: text.unwrap_or_else(|| place.name.clone()),
                        label,
                        dir: Directions::one(direction),
                    })
                })
                .collect()
        };
        for from in approaches {
            let f = &plan.nodes[from];
            // The board faces the walker coming from `from`: its normal points at them.
            let facing_deg = bearing_deg(j.x_m, j.y_m, f.x_m, f.y_m);
            let cues = cues_for(wrap_deg(facing_deg + 180.0));
            if !cues.is_empty() {
                signs.push(GeneratedSign::facing_walker(j, f, offset, cues));
            }
            if vertical {
                // And one facing whoever steps off the lift or stairs: out along the
                // corridor, far enough that a camera at the landing sees it (a board
                // beside the landing hangs above a camera's view).
                let cues = cues_for(facing_deg);
                let along_m = (f.x_m - j.x_m).hypot(f.y_m - j.y_m);
                if !cues.is_empty() {
                    signs.push(GeneratedSign::facing_landing(
                        j,
                        f,
                        LANDING_BOARD_M.min(0.45 * along_m),
                        cues,
                    ));
                }
            }
        }
    }
    let junction_boards: std::collections::BTreeSet<i64> =
        signs.iter().map(|s| s.junction_id).collect();
    signs.extend(name_boards(plan, options, &junction_boards));
    signs
}

/// Whether a place is a lift or stairs landing (its category says so).
fn is_landing(place: &Place) -> bool {
    place.category.as_deref().is_some_and(|c| {
        ["lift", "stairs", "escalator"]
            .iter()
            .any(|l| c.eq_ignore_ascii_case(l))
    })
}

/// The neighbours from which a walkable edge arrives at `node` (not on top of it), by id.
fn approaches(plan: &FloorPlan, node: usize) -> Vec<usize> {
    let j = &plan.nodes[node];
    let mut from: Vec<usize> = plan
        .incoming_walkable_starts(node)
        .into_iter()
        .filter(|&n| {
            let m = &plan.nodes[n];
            (m.x_m - j.x_m).hypot(m.y_m - j.y_m) > 0.05
        })
        .collect();
    from.sort_by_key(|&n| plan.nodes[n].id);
    from.dedup();
    from
}

/// How far out along the corridor from a landing the board facing the lift or stairs
/// stands: a board 2.2 m up is in a 1.2 m-high camera's view from about 1.4 m away.
const LANDING_BOARD_M: f64 = 2.5;

impl GeneratedSign {
    /// A board `along_m` from the landing `at` towards `towards`, facing the landing.
    fn facing_landing(at: &FloorNode, towards: &FloorNode, along_m: f64, cues: Vec<Cue>) -> Self {
        let out = bearing_deg(at.x_m, at.y_m, towards.x_m, towards.y_m).to_radians();
        GeneratedSign {
            junction_id: at.id,
            x_m: at.x_m + along_m * out.cos(),
            y_m: at.y_m + along_m * out.sin(),
            level: at.level,
            facing_deg: wrap_deg(out.to_degrees() + 180.0),
            cues,
        }
    }

    /// A board `offset_m` past `at` facing a walker arriving from `from`.
    fn facing_walker(at: &FloorNode, from: &FloorNode, offset_m: f64, cues: Vec<Cue>) -> Self {
        let facing_deg = bearing_deg(at.x_m, at.y_m, from.x_m, from.y_m);
        let h = wrap_deg(facing_deg + 180.0).to_radians();
        GeneratedSign {
            junction_id: at.id,
            x_m: at.x_m + offset_m * h.cos(),
            y_m: at.y_m + offset_m * h.sin(),
            level: at.level,
            facing_deg,
            cues,
        }
    }
}

/// A "you are here" board at every area ([`Place::is_area`]: a wing, an entrance, a lift
/// lobby) and every department ([`Place::is_department`]: its name over the entrance),
/// facing each way in, with the place's name as a locational cue. Areas carry no door
/// plate, and a department's plate may be missing, so this is how a robot without a floor
/// plan confirms it has arrived. A place at a signed junction (ids in `junction_boards`)
/// has its boards already: they list it as here, first.
fn name_boards(
    plan: &FloorPlan,
    options: &SignageOptions,
    junction_boards: &std::collections::BTreeSet<i64>,
) -> Vec<GeneratedSign> {
    let mut boards = Vec::new();
    for place in plan
        .places
        .iter()
        .filter(|p| p.is_area() || (options.department_boards && p.is_department()))
    {
        for &n in &place.access_nodes {
            let node = &plan.nodes[n];
            if junction_boards.contains(&node.id) {
                continue;
            }
            for from in approaches(plan, n) {
                let f = &plan.nodes[from];
                if f.level != node.level {
                    continue;
                }
                let along = (node.x_m - f.x_m).hypot(node.y_m - f.y_m);
                // A department's name hangs over its door: a board a metre past it, on a
                // corridor of doors 3 m apart, was as near the next door (a robot with no
                // floor plan arrived there).
                let most_m = if place.is_area() {
                    1.0
                } else {
                    DOOR_NAME_BOARD_M
                };
                let offset = options.offset_m.min(0.3 * along).clamp(0.01, most_m);
                let here = Cue {
                    place: place.name.clone(),
                    label: Label::Text,
                    dir: Directions::one(Direction::Locational),
                };
                boards.push(GeneratedSign::facing_walker(node, f, offset, vec![here]));
            }
        }
    }
    boards
}

/// How far past its door a department's name board hangs, at most.
const DOOR_NAME_BOARD_M: f64 = 0.3;

/// A line of a board: a place by name, or a range of room numbers.
enum Line {
    Place(usize),
    Range(ranges::RangeLine),
}

/// A number in [0, 1) from a junction id and a salt (splitmix64), to pick junctions
/// without a random source.
fn unit_hash(id: i64, salt: u64) -> f64 {
    let mut z = (id as u64) ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

fn normalize(name: &str) -> String {
    crate::cue::normalize_place_name(name)
}

/// Characters a line of the default board (1.2 m x 0.6 m) holds at its usual letter
/// height.
const DEFAULT_BOARD_CHARS: usize = 12;

/// The size of a board whose lines are longer than the default board holds ("Rooms 101
/// to 108"): as a sign maker does, the letters keep their height and the board grows
/// (about 7.5 cm a character and 11 cm a line, at most 2.4 m x 1.4 m); `None` keeps the
/// default size. A board that kept its size would print its lines in letters too small
/// to read from the viewpoint a robot reads it from.
fn board_size_m(cues: &[Cue]) -> Option<[f64; 2]> {
    let chars = cues.iter().map(|c| c.place.chars().count()).max()?;
    if chars <= DEFAULT_BOARD_CHARS {
        return None;
    }
    let width_m = (0.3 + 0.075 * chars as f64).clamp(1.2, 2.4);
    let height_m = (0.12 + 0.11 * cues.len() as f64).clamp(0.6, 1.4);
    Some([
        (width_m * 100.0).round() / 100.0,
        (height_m * 100.0).round() / 100.0,
    ])
}

/// Adds generated signs to the original GeoJSON, keeping every existing feature as it was
/// and giving the new ones ids above the largest in the file.
pub fn add_signs_to_geojson(original: &Value, signs: &[GeneratedSign]) -> Value {
    let mut out = original.clone();
    let max_id = original
        .get("features")
        .and_then(Value::as_array)
        .map(|fs| {
            fs.iter()
                .filter_map(|f| f.pointer("/properties/id").and_then(Value::as_i64))
                .max()
                .unwrap_or(0)
        })
        .unwrap_or(0);
    let first_id = (max_id / 1000 + 1) * 1000;
    if let Some(features) = out.get_mut("features").and_then(Value::as_array_mut) {
        for (i, s) in signs.iter().enumerate() {
            let mut metadata = json!({
                "kind": "sign",
                "level": s.level,
                "facing_deg": (s.facing_deg * 10.0).round() / 10.0,
                "cues": s.cues,
                "source": {"generator": "signnav map signage", "junction": s.junction_id},
            });
            if let Some(size_m) = board_size_m(&s.cues) {
                metadata["size_m"] = json!(size_m);
            }
            features.push(json!({
                "type": "Feature",
                "properties": {"id": first_id + i as i64, "metadata": metadata},
                "geometry": {"type": "Point", "coordinates": [s.x_m, s.y_m]}
            }));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;

    /// Every department of a generated building (seeds no rule was tuned on) carries its
    /// name over its door: a one-line locational board within 0.3 m of each access node
    /// that is not a signed junction (there the junction's boards list it as here).
    #[test]
    fn departments_carry_their_name_over_the_door() {
        let mut departments = 0;
        for seed in [973_001u64, 973_002, 973_003] {
            let value = generate(&GenerateOptions::mixed(seed)).unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            for place in plan.places.iter().filter(|p| p.is_department()) {
                departments += 1;
                for &n in &place.access_nodes {
                    let node = &plan.nodes[n];
                    let named_here = plan.signs.iter().any(|s| {
                        plan.sign_anchor_node(s) == Some(n)
                            && s.cues
                                .iter()
                                .any(|c| c.place == place.name && c.dir.is_locational())
                    });
                    let over_door = plan.signs.iter().any(|s| {
                        s.cues.len() == 1
                            && s.cues[0].place == place.name
                            && s.cues[0].dir.is_locational()
                            && (s.x_m - node.x_m).hypot(s.y_m - node.y_m) <= 0.3 + 1e-6
                    });
                    assert!(
                        named_here || over_door,
                        "seed {seed}: {} has no name board at node {}",
                        place.name,
                        node.id
                    );
                }
            }
        }
        assert!(departments >= 10, "{departments} departments");
    }
}
