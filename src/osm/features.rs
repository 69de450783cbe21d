//! What each OSM element is to a robot (Simple Indoor Tagging and the pedestrian tags of
//! ordinary OSM): walkable space, a path, a room, a lift or a staircase, a door, a place
//! of interest; its floors; its shape in the local metric frame; its place name.

use super::levels::{feature_levels, parse_levels};
use super::read::{OsmData, OsmNode, OsmWay, Tags};
use geo::{Coord, LineString, Polygon};
use std::collections::{BTreeSet, HashMap};

/// East-north metres around an origin (an equirectangular projection: at building scale,
/// under a kilometre, it is within centimetres of a proper local tangent plane).
#[derive(Clone, Copy, Debug)]
pub struct LocalFrame {
    pub origin_lat: f64,
    pub origin_lon: f64,
}

const EARTH_RADIUS_M: f64 = 6_371_008.8;

impl LocalFrame {
    /// The frame centred on the middle of the nodes' bounding box.
    pub fn around(nodes: &HashMap<i64, OsmNode>) -> LocalFrame {
        let (mut lat0, mut lat1, mut lon0, mut lon1) = (90.0f64, -90.0f64, 180.0f64, -180.0f64);
        for n in nodes.values() {
            lat0 = lat0.min(n.lat);
            lat1 = lat1.max(n.lat);
            lon0 = lon0.min(n.lon);
            lon1 = lon1.max(n.lon);
        }
        if nodes.is_empty() {
            return LocalFrame {
                origin_lat: 0.0,
                origin_lon: 0.0,
            };
        }
        LocalFrame {
            origin_lat: (lat0 + lat1) / 2.0,
            origin_lon: (lon0 + lon1) / 2.0,
        }
    }

    pub fn project(&self, lat: f64, lon: f64) -> [f64; 2] {
        let k = std::f64::consts::PI / 180.0 * EARTH_RADIUS_M;
        [
            (lon - self.origin_lon) * k * (self.origin_lat * std::f64::consts::PI / 180.0).cos(),
            (lat - self.origin_lat) * k,
        ]
    }
}

/// What an element is to the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Corridors, halls, platforms: walked through, centre lines drawn.
    WalkArea,
    /// A footway, corridor line, steps or escalator: walked along.
    Path,
    /// A room, shop or office: a place reached through its doors.
    Room,
    Lift,
    /// A staircase drawn as a room or area over several floors.
    Stairs,
}

/// The shape of a feature.
#[derive(Clone, Debug)]
pub enum Shape {
    Line(Vec<i64>),
    /// A closed outline (its OSM nodes, for doors) and the polygon in metres.
    Area {
        outline: Vec<i64>,
        polygon: Polygon<f64>,
    },
}

#[derive(Clone, Debug)]
pub struct Feature {
    /// "way 123" or "relation 45", for the report.
    pub label: String,
    pub tags: Tags,
    pub role: Role,
    pub shape: Shape,
    pub floors: BTreeSet<i64>,
    /// The `level` tag alone spans several floors (a staircase, a flight of steps).
    pub spans_floors: bool,
}

fn is_closed(refs: &[i64]) -> bool {
    refs.len() >= 4 && refs.first() == refs.last()
}

/// The role of a way or multipolygon by its tags; `None` for what a robot does not use
/// (roads, rails, walls, buildings).
pub fn role_of(tags: &Tags, closed: bool) -> Option<Role> {
    let indoor = tags.get("indoor");
    let highway = tags.get("highway");
    let stairs = tags.is("stairs", "yes") || (closed && highway == Some("steps"));
    if highway == Some("elevator")
        || tags.is("building:part", "elevator")
        || tags.is("elevator", "yes") && indoor == Some("room")
    {
        return Some(Role::Lift);
    }
    if closed && stairs && matches!(indoor, Some("room" | "area" | "corridor")) {
        return Some(Role::Stairs);
    }
    let platform = tags.is("public_transport", "platform")
        || tags.is("railway", "platform")
        || highway == Some("platform");
    let area_tagged = tags.is("area", "yes");
    if closed
        && (matches!(indoor, Some("corridor" | "area" | "lobby"))
            || (platform && (area_tagged || closed))
            || (area_tagged && matches!(highway, Some("pedestrian" | "footway" | "corridor"))))
    {
        return Some(Role::WalkArea);
    }
    if closed
        && (indoor == Some("room")
            || (indoor.is_some() && (tags.has("shop") || tags.is("amenity", "toilets"))))
    {
        return Some(Role::Room);
    }
    let path_highway = matches!(
        highway,
        Some("footway" | "corridor" | "path" | "pedestrian" | "steps" | "platform")
    );
    if path_highway || indoor == Some("pathway") || platform || tags.has("conveying") {
        return Some(Role::Path);
    }
    None
}

/// The features of `data` in the frame, and why others were left out.
pub fn features(data: &OsmData, frame: &LocalFrame, dropped: &mut Vec<String>) -> Vec<Feature> {
    let mut out = Vec::new();
    let ways_by_id: HashMap<i64, &OsmWay> = data.ways.iter().map(|w| (w.id, w)).collect();
    let drop = |dropped: &mut Vec<String>, what: String| {
        if dropped.len() < 10_000 {
            dropped.push(what);
        }
    };
    for way in &data.ways {
        let closed = is_closed(&way.refs);
        let Some(role) = role_of(&way.tags, closed) else {
            continue;
        };
        let label = format!("way {}", way.id);
        let missing = way
            .refs
            .iter()
            .filter(|r| !data.nodes.contains_key(r))
            .count();
        if way.refs.len() < 2 || missing > 0 {
            drop(
                dropped,
                format!(
                    "{label}: {missing} of its {} nodes are not in the file",
                    way.refs.len()
                ),
            );
            continue;
        }
        let Some((floors, spans_floors)) = floors_of(&way.tags) else {
            drop(
                dropped,
                format!("{label}: level {:?} names no floor", way.tags.get("level")),
            );
            continue;
        };
        let shape = if closed && role != Role::Path {
            let ring = ring_of(&way.refs, data, frame);
            Shape::Area {
                outline: way.refs.clone(),
                polygon: Polygon::new(ring, vec![]),
            }
        } else {
            Shape::Line(way.refs.clone())
        };
        out.push(Feature {
            label,
            tags: way.tags.clone(),
            role,
            shape,
            floors,
            spans_floors,
        });
    }
    for relation in &data.relations {
        if !relation.tags.is("type", "multipolygon") {
            continue;
        }
        let Some(role) = role_of(&relation.tags, true) else {
            continue;
        };
        let label = format!("relation {}", relation.id);
        let Some((floors, spans_floors)) = floors_of(&relation.tags) else {
            drop(
                dropped,
                format!(
                    "{label}: level {:?} names no floor",
                    relation.tags.get("level")
                ),
            );
            continue;
        };
        let member_ways = |role: &str| -> Vec<&OsmWay> {
            relation
                .members
                .iter()
                .filter(|m| {
                    m.kind == "way" && (m.role == role || (role == "outer" && m.role.is_empty()))
                })
                .filter_map(|m| ways_by_id.get(&m.id).copied())
                .collect()
        };
        let outers = join_rings(&member_ways("outer"));
        let inners = join_rings(&member_ways("inner"));
        if outers.is_empty() {
            drop(
                dropped,
                format!("{label}: its outer ways do not close a ring (or are not in the file)"),
            );
            continue;
        }
        for outer in outers {
            if outer.iter().any(|r| !data.nodes.contains_key(r)) {
                continue;
            }
            let holes: Vec<LineString<f64>> = inners
                .iter()
                .filter(|r| r.iter().all(|n| data.nodes.contains_key(n)))
                .map(|r| ring_of(r, data, frame))
                .collect();
            out.push(Feature {
                label: label.clone(),
                tags: relation.tags.clone(),
                role,
                shape: Shape::Area {
                    outline: outer.clone(),
                    polygon: Polygon::new(ring_of(&outer, data, frame), holes),
                },
                floors: floors.clone(),
                spans_floors,
            });
        }
    }
    out
}

/// The floors of a feature and whether its own `level` spans several.
pub fn floors_of(tags: &Tags) -> Option<(BTreeSet<i64>, bool)> {
    let floors = feature_levels(tags.get("level"), tags.get("repeat_on"))?;
    let spans = tags
        .get("level")
        .and_then(parse_levels)
        .is_some_and(|l| l.len() > 1);
    Some((floors, spans))
}

fn ring_of(refs: &[i64], data: &OsmData, frame: &LocalFrame) -> LineString<f64> {
    LineString::from(
        refs.iter()
            .filter_map(|r| data.nodes.get(r))
            .map(|n| {
                let [x, y] = frame.project(n.lat, n.lon);
                Coord { x, y }
            })
            .collect::<Vec<_>>(),
    )
}

/// Joins ways end to end into closed rings (a multipolygon's outer or inner members);
/// ways that close nothing are left out. Bounded: each way is used once.
fn join_rings(ways: &[&OsmWay]) -> Vec<Vec<i64>> {
    let mut unused: Vec<Vec<i64>> = ways
        .iter()
        .filter(|w| w.refs.len() >= 2)
        .map(|w| w.refs.clone())
        .collect();
    let mut rings = Vec::new();
    while let Some(mut ring) = unused.pop() {
        let mut grew = true;
        while grew && ring.first() != ring.last() {
            grew = false;
            let end = *ring.last().unwrap_or(&0);
            if let Some(i) = unused
                .iter()
                .position(|w| w.first() == Some(&end) || w.last() == Some(&end))
            {
                let mut next = unused.swap_remove(i);
                if next.first() != Some(&end) {
                    next.reverse();
                }
                ring.extend(next.into_iter().skip(1));
                grew = true;
            }
        }
        if ring.len() >= 4 && ring.first() == ring.last() {
            rings.push(ring);
        }
    }
    rings
}

/// A place's name, other names and category from its tags, `None` for a room with no
/// name, number or kind to go to. Rooms go by their number (`ref`), as their plates do,
/// with the name kept as an alias ("3078", also "Fachschaftsrat Informatik", "Room 3078");
/// shops and amenities go by their name.
pub fn place_of(tags: &Tags, role: Role) -> Option<(String, Vec<String>, String)> {
    let clean = |s: Option<&str>| {
        s.map(str::trim)
            .filter(|s| !s.is_empty() && s.len() <= 120)
            .map(str::to_string)
    };
    let name = clean(tags.get("name")).or_else(|| clean(tags.get("name:en")));
    let reference = clean(tags.get("ref")).or_else(|| clean(tags.get("local_ref")));
    let toilets = tags.is("amenity", "toilets") || tags.is("toilets", "yes");
    let platform = tags.is("public_transport", "platform") || tags.is("railway", "platform");
    let category = match role {
        Role::Lift => "lift".to_string(),
        Role::Stairs => "stairs".to_string(),
        _ if toilets => "toilet".to_string(),
        _ if platform => "platform".to_string(),
        _ if tags.has("shop") => "shop".to_string(),
        Role::WalkArea => "area".to_string(),
        _ => match tags.get("amenity") {
            Some(a) if !a.is_empty() && a.len() <= 40 => a.to_string(),
            _ => "room".to_string(),
        },
    };
    let mut aliases = Vec::new();
    let main = match role {
        Role::Lift => name.clone().unwrap_or_else(|| "Lift".to_string()),
        Role::Stairs => name.clone().unwrap_or_else(|| "Stairs".to_string()),
        _ if toilets => name.clone().unwrap_or_else(|| "Toilets".to_string()),
        _ if platform => match (&name, &reference) {
            (Some(n), _) => n.clone(),
            (None, Some(r)) => format!("Platform {r}"),
            (None, None) => return None,
        },
        _ if tags.has("shop") || tags.has("amenity") => {
            name.clone().or_else(|| reference.clone())?
        }
        _ => reference.clone().or_else(|| name.clone())?,
    };
    for other in [&name, &reference].into_iter().flatten() {
        if *other != main && !aliases.contains(other) {
            aliases.push(other.clone());
        }
    }
    if platform {
        if let Some(r) = &reference {
            for part in r
                .split(';')
                .map(str::trim)
                .filter(|p| !p.is_empty())
                .take(8)
            {
                aliases.push(format!("Platform {part}"));
            }
        }
    }
    // A bare room number is also what a person says: "room 3078".
    if let Some(r) = &reference {
        if category == "room" && r.chars().any(|c| c.is_ascii_digit()) && r.len() <= 16 {
            aliases.push(format!("Room {r}"));
        }
    }
    aliases.retain(|a| a != &main);
    aliases.dedup();
    Some((main, aliases, category))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tags(pairs: &[(&str, &str)]) -> Tags {
        Tags(
            pairs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        )
    }

    #[test]
    fn roles_follow_simple_indoor_tagging() {
        assert_eq!(
            role_of(&tags(&[("indoor", "corridor")]), true),
            Some(Role::WalkArea)
        );
        assert_eq!(
            role_of(&tags(&[("indoor", "room")]), true),
            Some(Role::Room)
        );
        assert_eq!(
            role_of(&tags(&[("indoor", "room"), ("stairs", "yes")]), true),
            Some(Role::Stairs)
        );
        assert_eq!(
            role_of(&tags(&[("indoor", "room"), ("highway", "elevator")]), true),
            Some(Role::Lift)
        );
        assert_eq!(
            role_of(&tags(&[("building:part", "elevator")]), true),
            Some(Role::Lift)
        );
        assert_eq!(
            role_of(&tags(&[("highway", "footway")]), false),
            Some(Role::Path)
        );
        assert_eq!(
            role_of(&tags(&[("highway", "steps")]), false),
            Some(Role::Path)
        );
        assert_eq!(
            role_of(&tags(&[("indoor", "pathway")]), false),
            Some(Role::Path)
        );
        assert_eq!(
            role_of(
                &tags(&[("public_transport", "platform"), ("area", "yes")]),
                true
            ),
            Some(Role::WalkArea)
        );
        assert_eq!(role_of(&tags(&[("highway", "tertiary")]), false), None);
        assert_eq!(role_of(&tags(&[("indoor", "wall")]), false), None);
        assert_eq!(role_of(&tags(&[("building", "university")]), true), None);
    }

    #[test]
    fn rooms_go_by_number_and_shops_by_name() {
        let (name, aliases, category) =
            place_of(&tags(&[("indoor", "room"), ("ref", "3078")]), Role::Room).unwrap();
        assert_eq!((name.as_str(), category.as_str()), ("3078", "room"));
        assert_eq!(aliases, ["Room 3078"]);
        let (name, aliases, _) = place_of(
            &tags(&[
                ("indoor", "room"),
                ("ref", "2101"),
                ("name", "Fachschaftsrat Informatik"),
            ]),
            Role::Room,
        )
        .unwrap();
        assert_eq!(name, "2101");
        assert!(aliases.contains(&"Fachschaftsrat Informatik".to_string()));
        let (name, aliases, category) = place_of(
            &tags(&[
                ("indoor", "room"),
                ("shop", "books"),
                ("name", "Relay"),
                ("ref", "02/552"),
            ]),
            Role::Room,
        )
        .unwrap();
        assert_eq!((name.as_str(), category.as_str()), ("Relay", "shop"));
        assert_eq!(aliases, ["02/552"]);
        let (name, _, category) = place_of(
            &tags(&[("amenity", "toilets"), ("indoor", "room")]),
            Role::Room,
        )
        .unwrap();
        assert_eq!((name.as_str(), category.as_str()), ("Toilets", "toilet"));
        assert!(place_of(&tags(&[("indoor", "room")]), Role::Room).is_none());
        let (name, aliases, category) = place_of(
            &tags(&[
                ("public_transport", "platform"),
                ("name", "Bahnsteig Gleis 5+6"),
                ("ref", "5;6"),
            ]),
            Role::WalkArea,
        )
        .unwrap();
        assert_eq!(
            (name.as_str(), category.as_str()),
            ("Bahnsteig Gleis 5+6", "platform")
        );
        assert!(
            aliases.contains(&"Platform 5".to_string())
                && aliases.contains(&"Platform 6".to_string())
        );
    }

    #[test]
    fn the_frame_is_metres_east_and_north() {
        let frame = LocalFrame {
            origin_lat: 51.0,
            origin_lon: 13.7,
        };
        let [x, y] = frame.project(51.001, 13.7);
        assert!(x.abs() < 1e-9 && (y - 111.195).abs() < 0.01, "{x} {y}");
        let [x, _] = frame.project(51.0, 13.701);
        assert!((x - 69.98).abs() < 0.05, "{x}");
    }
}
