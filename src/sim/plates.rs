//! Door plates as a building has them and as a camera reads them. A plate hangs on the
//! corridor wall beside a room's door and carries the room's name (a wing, a lobby, an
//! entrance or a lift has none: those are signed by boards); some doors carry plates of
//! rooms that are nobody's goal ("Plant Room", "Store 2-114"), some plates are missing and
//! some are stale (an old name). A plate is legible only inside the camera's field of
//! view, within a range set by its text height, below [`MAX_PLATE_INCIDENCE_DEG`] off its
//! normal and with no wall between, so a robot that stops beside a door must turn to read
//! it. The simulator and `sim-robot` draw the same plates in the same places
//! ([`door_plates`] is seeded by the plan's name, not the run).

use crate::floorplan::{FloorPlan, SignFeature};
use crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Which doors carry plates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum PlateModel {
    /// Rooms' doors, as buildings have them: no plate for a wing, an area, an entrance,
    /// a lift or stairs; foreign plates on other doors; some plates missing or stale.
    #[default]
    Rooms,
    /// A plate at every place's door (wings and lobbies too), none missing, stale or
    /// foreign: what plates give at most.
    All,
    /// No plates at all: arrival and localization without them.
    Off,
}

impl PlateModel {
    pub fn name(self) -> &'static str {
        match self {
            PlateModel::Rooms => "rooms",
            PlateModel::All => "all",
            PlateModel::Off => "off",
        }
    }
}

/// Id of the first door plate [`door_plates`] makes (clear of any floor plan's signs; the
/// plates `sim-robot` draws share the range).
pub const DOOR_PLATE_ID_BASE: i64 = crate::board_drawing::DOOR_PLATE_ID_BASE;
/// The height of a plate's centre (beside a door, at eye height; its size is
/// `board_drawing::DOOR_PLATE_SIZE_M`).
pub const DOOR_PLATE_HEIGHT_M: f64 = 1.6;
/// Height of a plate's letters (room plates carry 50-100 mm text).
pub const PLATE_TEXT_HEIGHT_M: f64 = 0.08;
/// The OCR reads a line whose letters are at least this many pixels high.
pub const MIN_LEGIBLE_TEXT_PX: f64 = 8.0;
/// A plate seen more than this far off its normal is not read.
pub const MAX_PLATE_INCIDENCE_DEG: f64 = 60.0;
/// A robot reads the door plates it has seen within this of where it stands (odometry
/// frame; the rendered camera and the ROS world): a plate hangs about 1.1 m from its
/// door's node (on the wall, beside the door), and its plane fit lands within a few
/// decimetres of it.
pub const PLATE_REACH_M: f64 = 1.5;
/// How far beside the door (along the wall) the plate hangs.
const BESIDE_DOOR_M: f64 = 0.6;
/// Share of room plates missing, and of the rest stale (another room's old name).
const MISSING_SHARE: f64 = 0.08;
const STALE_SHARE: f64 = 0.04;
/// Share of corridor nodes that are no place's door yet carry a plate of a room nobody
/// asks for.
const FOREIGN_SHARE: f64 = 0.25;
/// Rooms on no floor plan (plant, stores, offices) whose plates are on some doors.
const FOREIGN_ROOMS: [&str; 8] = [
    "Plant Room",
    "Store",
    "Cleaner",
    "Riser",
    "Switch Room",
    "Staff Only",
    "Office",
    "Linen Store",
];

/// How far a plate with letters `text_height_m` high is legible to a camera with this
/// focal length (pixels).
pub fn legible_range_m(text_height_m: f64, focal_px: f64) -> f64 {
    text_height_m * focal_px / MIN_LEGIBLE_TEXT_PX
}

/// The door plates of `plan` under `model`, as boards (one-line, no arrow), seeded by the
/// plan's name so that every world of one building hangs the same plates.
pub fn door_plates(plan: &FloorPlan, model: PlateModel) -> Vec<SignFeature> {
    if model == PlateModel::Off {
        return Vec::new();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(name_seed(&plan.name));
    let mut plates = Vec::new();
    let mut doors = std::collections::BTreeSet::new();
    let names: Vec<&str> = plan.places.iter().map(|p| p.name.as_str()).collect();
    for place in &plan.places {
        let plated = model == PlateModel::All || !place.is_area();
        for &n in &place.access_nodes {
            doors.insert(n);
            if !plated {
                continue;
            }
            let mut text = place.name.clone();
            if model == PlateModel::Rooms {
                if rng.random_bool(MISSING_SHARE) {
                    continue;
                }
                if rng.random_bool(STALE_SHARE) {
                    text = names.choose(&mut rng).map_or(text, |s| s.to_string());
                }
            }
            let toward = (place.node != n).then(|| {
                let p = &plan.nodes[place.node];
                (p.x_m, p.y_m)
            });
            if let Some(board) = plate_at(plan, n, toward, text, plates.len()) {
                plates.push(board);
            }
        }
    }
    if model == PlateModel::Rooms {
        for n in 0..plan.nodes.len() {
            let corridor = plan.outgoing_walkable(n).len() == 2;
            if doors.contains(&n) || !corridor || !rng.random_bool(FOREIGN_SHARE) {
                continue;
            }
            let room = FOREIGN_ROOMS.choose(&mut rng).copied().unwrap_or("Store");
            let number = rng.random_range(1..200);
            let text = format!("{room} {}-{number:03}", plan.nodes[n].level);
            if let Some(board) = plate_at(plan, n, None, text, plates.len()) {
                plates.push(board);
            }
        }
    }
    plates
}

/// FNV-1a of the plan's name: a seed that is the same in every process.
fn name_seed(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A plate for the door at route node `n`, on the corridor wall: towards `toward` (a room
/// drawn off the corridor), at the end of a dead end, or else on the left wall of the
/// node's first corridor; beside the door, facing into the corridor.
fn plate_at(
    plan: &FloorPlan,
    n: usize,
    toward: Option<(f64, f64)>,
    text: String,
    index: usize,
) -> Option<SignFeature> {
    let node = &plan.nodes[n];
    let flat: Vec<f64> = plan
        .outgoing_walkable(n)
        .into_iter()
        .filter(|&e| plan.nodes[plan.edge_end(e)].level == node.level)
        .filter_map(|e| plan.edge_bearing_deg(e))
        .collect();
    let first = *flat.first()?;
    let door_deg = match toward {
        Some((x, y)) if (x - node.x_m).hypot(y - node.y_m) > 0.3 => {
            (y - node.y_m).atan2(x - node.x_m).to_degrees()
        }
        // A dead end: the door closes the corridor's end.
        _ if flat.len() == 1 => first + 180.0,
        _ => first + 90.0,
    };
    let d = door_deg.to_radians();
    let wall_m = DEFAULT_CORRIDOR_WIDTH_M / 2.0 - 0.05;
    let (along_x, along_y) = (-d.sin(), d.cos());
    Some(crate::board_drawing::plate_board(
        DOOR_PLATE_ID_BASE + index as i64,
        [
            node.x_m + wall_m * d.cos() + BESIDE_DOOR_M * along_x,
            node.y_m + wall_m * d.sin() + BESIDE_DOOR_M * along_y,
        ],
        node.level,
        crate::geometry::wrap_deg(door_deg + 180.0),
        &text,
        DOOR_PLATE_HEIGHT_M,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn plan() -> FloorPlan {
        crate::floorplan::FloorPlan::load(std::path::Path::new("maps/hospital.geojson"))
            .expect("hospital loads")
    }

    #[test]
    fn areas_have_no_plate_and_rooms_do() {
        let plan = plan();
        let all = door_plates(&plan, PlateModel::All);
        let rooms = door_plates(&plan, PlateModel::Rooms);
        let text = |p: &SignFeature| p.cues[0].place.clone();
        assert!(all.iter().any(|p| text(p) == "Tower B"));
        assert!(!rooms.iter().any(|p| text(p) == "Tower B"));
        assert!(rooms
            .iter()
            .any(|p| text(p) == "Radiology" || text(p) == "Wards"));
        assert!(door_plates(&plan, PlateModel::Off).is_empty());
    }

    #[test]
    fn the_same_plan_gets_the_same_plates_and_plates_face_the_corridor() {
        let plan = plan();
        let a = door_plates(&plan, PlateModel::Rooms);
        assert_eq!(
            format!("{a:?}"),
            format!("{:?}", door_plates(&plan, PlateModel::Rooms))
        );
        for p in &a {
            // Every plate is within reach of the node it was hung for: beside the wall.
            let nearest = plan
                .nodes
                .iter()
                .filter(|n| n.level == p.level)
                .map(|n| (n.x_m - p.x_m).hypot(n.y_m - p.y_m))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1.5,
                "plate {} is {nearest:.2} m off",
                p.cues[0].place
            );
        }
    }

    /// A corridor along x from (0, 0) to (20, 0): "Room 5" is a door on its line at
    /// (10, 0), "Store" a dead-end spur up to (15, 5); optionally a wall across the spur.
    fn rooms(wall_across_spur: bool) -> Arc<FloorPlan> {
        let wall = if wall_across_spur {
            r#",{"type":"Feature","properties":{"id":90,"metadata":{"kind":"wall"}},"geometry":{"type":"LineString","coordinates":[[13,4],[17,4]]}}"#
        } else {
            ""
        };
        let node = |id: i64, x: f64, y: f64, meta: &str| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id}{meta}}},"geometry":{{"type":"Point","coordinates":[{x},{y}]}}}}"#
            )
        };
        let edge = |id: i64, a: i64, b: i64, p: [f64; 2], q: [f64; 2]| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id},"startid":{a},"endid":{b}}},"geometry":{{"type":"LineString","coordinates":[[{},{}],[{},{}]]}}}}"#,
                p[0], p[1], q[0], q[1]
            )
        };
        let room = r#","metadata":{"name":"Room 5","category":"room"}"#;
        let store = r#","metadata":{"name":"Store","category":"room"}"#;
        let features = [
            node(1, 0.0, 0.0, ""),
            node(2, 10.0, 0.0, room),
            node(3, 15.0, 0.0, ""),
            node(4, 20.0, 0.0, ""),
            node(5, 15.0, 5.0, store),
            edge(10, 1, 2, [0.0, 0.0], [10.0, 0.0]),
            edge(11, 2, 1, [10.0, 0.0], [0.0, 0.0]),
            edge(12, 2, 3, [10.0, 0.0], [15.0, 0.0]),
            edge(13, 3, 2, [15.0, 0.0], [10.0, 0.0]),
            edge(14, 3, 4, [15.0, 0.0], [20.0, 0.0]),
            edge(15, 4, 3, [20.0, 0.0], [15.0, 0.0]),
            edge(16, 3, 5, [15.0, 0.0], [15.0, 5.0]),
            edge(17, 5, 3, [15.0, 5.0], [15.0, 0.0]),
        ];
        let text = format!(
            r#"{{"type":"FeatureCollection","features":[{}{wall}]}}"#,
            features.join(",")
        );
        Arc::new(crate::floorplan::parse_floor_plan(&text, "rooms").expect("plan"))
    }

    /// What the camera reads of the plates from `(x, y)` facing `heading_deg`, with
    /// perfect sensors (no misses, no misreads).
    fn read_from(plan: &Arc<FloorPlan>, x: f64, y: f64, heading_deg: f64) -> Vec<String> {
        let mut w = crate::sim::SimWorld::new(
            Arc::clone(plan),
            crate::sim::SimConfig {
                sensors: crate::sim::SensorNoise::IDEAL,
                odometry_noise: None,
                plates: PlateModel::All,
                ..crate::sim::SimConfig::default()
            },
            0,
            0.0,
            1,
            Box::new(crate::sim::perception::OraclePerception),
        );
        w.pose.x_m = x;
        w.pose.y_m = y;
        w.pose.heading_rad = heading_deg.to_radians();
        w.place_plates()
    }

    #[test]
    fn a_plate_is_read_only_in_view_in_range_not_oblique_and_not_through_a_wall() {
        let plan = rooms(false);
        let store = vec!["Store".to_string()];
        // The store's plate closes the spur's end, facing down it (about (14.4, 5.95)).
        assert_eq!(read_from(&plan, 15.0, 3.5, 90.0), store, "head-on, 2.5 m");
        assert!(
            read_from(&plan, 15.0, 0.5, 90.0).is_empty(),
            "5.5 m: too far"
        );
        assert!(
            read_from(&plan, 15.0, 3.5, -90.0).is_empty(),
            "behind the camera"
        );
        assert!(
            read_from(&plan, 15.0, 3.5, 0.0).is_empty(),
            "outside the field of view"
        );
        let walled = rooms(true);
        assert!(
            read_from(&walled, 15.0, 3.0, 90.0).is_empty(),
            "behind a wall"
        );
        // Room 5's plate is on a side wall beside its door: abeam of a robot at the
        // door looking down the corridor, and too oblique from along the corridor.
        let room = vec!["Room 5".to_string()];
        assert!(
            read_from(&plan, 10.0, 0.0, 0.0).is_empty(),
            "abeam: out of view"
        );
        assert!(
            read_from(&plan, 7.0, 0.0, 0.0).is_empty(),
            "from along the corridor: too oblique"
        );
        let side_deg = [90.0, -90.0]
            .into_iter()
            .find(|&h| read_from(&plan, 10.0, 0.0, h) == room);
        assert!(side_deg.is_some(), "turned to the wall, the plate is read");
    }

    #[test]
    fn legible_range_follows_text_height() {
        let f = 320.0;
        let r = legible_range_m(PLATE_TEXT_HEIGHT_M, f);
        assert!((2.0..=4.0).contains(&r), "{r}");
        assert!(legible_range_m(0.16, f) > 1.9 * r);
    }
}
