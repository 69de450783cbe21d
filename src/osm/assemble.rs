//! From OSM features to the route network: walkable space per floor (the union of its
//! polygons, then centre lines), paths, doors joined to the corridor they open on, rooms
//! reached through their doors, lifts and staircases across floors, named places.

mod between_floors;

use super::centreline::centre_lines;
use super::features::{place_of, Feature, LocalFrame, Role, Shape};
use super::network::{LinkKind, Network, PlaceSpec};
use super::read::{OsmData, Tags};
use super::ImportReport;
use geo::{Contains, Distance, Euclidean, InteriorPoint, MultiPolygon, Orient, Point, Polygon};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// A door opens on walkable space when it is within this of its polygon or a path.
const DOOR_ON_SPACE_M: f64 = 0.75;
/// How far from the corridor's centre line a door on its wall may be (a hall's wall).
const DOOR_TO_CENTRE_M: f64 = 25.0;
/// A room with no door mapped is joined to a corridor this close to its outline.
const DOORLESS_ROOM_M: f64 = 8.0;
/// A lift, a point of interest or an entrance is joined to walkable space this close.
const POINT_JOIN_M: f64 = 12.0;
/// A path's end is joined to a corridor's centre line this close, or to another path
/// this close (a footway drawn to a corridor without a shared node).
const PATH_END_TO_AREA_M: f64 = 3.0;
const PATH_END_TO_PATH_M: f64 = 1.0;
/// Route nodes closer than this are one (a robot stops at junctions it can tell apart).
const MIN_EDGE_M: f64 = 2.0;
/// Two ways leaving a node closer in bearing than this are one opening to a robot.
const MIN_WAY_ANGLE_DEG: f64 = 25.0;
/// Travel costs beyond length: a lift ride (waiting included) per floor, a staircase per
/// floor, an escalator per floor.
pub const LIFT_COST_PER_FLOOR_M: f64 = 12.0;
pub const LIFT_COST_BASE_M: f64 = 8.0;
pub const STAIRS_COST_PER_FLOOR_M: f64 = 15.0;
pub const ESCALATOR_COST_PER_FLOOR_M: f64 = 6.0;

/// The network of `features` (from `data`, in `frame`); what was dropped goes to `report`.
pub fn assemble(
    data: &OsmData,
    frame: &LocalFrame,
    features: &[Feature],
    report: &mut ImportReport,
) -> Network {
    let mut net = Network::default();
    let mut b = Builder {
        data,
        frame,
        net: &mut net,
        report,
        way_vertex: HashMap::new(),
        door_vertex: HashMap::new(),
        walk_space: BTreeMap::new(),
    };
    b.walkable_space(features);
    b.paths(features);
    b.doors(features);
    b.rooms(features);
    b.shafts(features);
    b.point_places();
    net.contract_short_links(MIN_EDGE_M);
    net.separate_close_ways(MIN_WAY_ANGLE_DEG);
    net.contract_short_links(MIN_EDGE_M);
    net
}

struct Builder<'a> {
    data: &'a OsmData,
    frame: &'a LocalFrame,
    net: &'a mut Network,
    report: &'a mut ImportReport,
    /// (OSM node, floor) to its vertex, for paths that share nodes.
    way_vertex: HashMap<(i64, i64), usize>,
    /// (OSM node, floor) of a door joined to walkable space, to its vertex.
    door_vertex: HashMap<(i64, i64), usize>,
    /// Walkable polygons of each floor (their union).
    walk_space: BTreeMap<i64, MultiPolygon<f64>>,
}

impl Builder<'_> {
    fn xy(&self, node: i64) -> Option<[f64; 2]> {
        self.data
            .nodes
            .get(&node)
            .map(|n| self.frame.project(n.lat, n.lon))
    }

    fn on_walk_space(&self, level: i64, p: [f64; 2], within_m: f64) -> bool {
        self.walk_space.get(&level).is_some_and(|space| {
            let point = Point::new(p[0], p[1]);
            space.contains(&point)
                || space.0.iter().any(|poly| {
                    Euclidean.distance(&point, poly.exterior()) <= within_m
                        || poly
                            .interiors()
                            .iter()
                            .any(|r| Euclidean.distance(&point, r) <= within_m)
                })
        })
    }

    /// Corridors, halls and platforms: the union per floor, then its centre lines.
    fn walkable_space(&mut self, features: &[Feature]) {
        let mut per_floor: BTreeMap<i64, Vec<Polygon<f64>>> = BTreeMap::new();
        for f in features.iter().filter(|f| f.role == Role::WalkArea) {
            if let Shape::Area { polygon, .. } = &f.shape {
                for &floor in &f.floors {
                    per_floor
                        .entry(floor)
                        .or_default()
                        .push(polygon.orient(geo::orient::Direction::Default));
                }
            }
        }
        for (floor, polygons) in per_floor {
            let union = geo::unary_union(polygons.iter());
            for polygon in &union.0 {
                let skeleton = centre_lines(polygon, 0.75);
                let base = self.net.vertices.len();
                for p in &skeleton.points {
                    self.net.add_vertex(*p, floor);
                }
                for &(a, b) in &skeleton.edges {
                    self.net
                        .add_link(base + a, base + b, LinkKind::Walk { skeleton: true }, None);
                }
            }
            self.report.walkable_polygons += polygons.len();
            self.walk_space.insert(floor, union);
        }
    }

    /// Makes vertex `v` the place `name` (one of a room's floors, a lift's floor...).
    fn mark_place(&mut self, v: usize, name: &str, aliases: &[String], category: &str) {
        self.net.places.push((
            v,
            PlaceSpec {
                name: name.to_string(),
                aliases: aliases.to_vec(),
                category: category.to_string(),
            },
        ));
    }

    fn way_vertex(&mut self, node: i64, floor: i64) -> Option<usize> {
        if let Some(&v) = self.way_vertex.get(&(node, floor)) {
            return Some(v);
        }
        let xy = self.xy(node)?;
        let v = self.net.add_vertex(xy, floor);
        self.way_vertex.insert((node, floor), v);
        Some(v)
    }

    /// Footways, corridor lines, steps and escalators: on one floor each segment a link;
    /// over two floors one ride from the lower end to the upper.
    fn paths(&mut self, features: &[Feature]) {
        let mut ends: Vec<usize> = Vec::new();
        for f in features.iter().filter(|f| f.role == Role::Path) {
            let Shape::Line(refs) = &f.shape else {
                continue;
            };
            if f.spans_floors {
                self.floor_changing_path(f, refs);
                continue;
            }
            for &floor in &f.floors {
                let mut previous: Option<usize> = None;
                for &n in refs {
                    let Some(v) = self.way_vertex(n, floor) else {
                        continue;
                    };
                    if let Some(p) = previous {
                        if p != v {
                            self.net
                                .add_link(p, v, LinkKind::Walk { skeleton: false }, None);
                        }
                    }
                    previous = Some(v);
                }
                for n in [refs.first(), refs.last()].into_iter().flatten() {
                    if let Some(&v) = self.way_vertex.get(&(*n, floor)) {
                        ends.push(v);
                    }
                }
            }
            self.report.paths += 1;
        }
        // Join path ends and vertices inside walkable space to the centre lines, and loose
        // ends to a path they stop at.
        let degree = self.net.walk_degree();
        let mut inside: Vec<usize> = self
            .way_vertex
            .values()
            .copied()
            .filter(|&v| {
                self.on_walk_space(self.net.vertices[v].level, self.net.vertices[v].xy, 0.0)
            })
            .collect();
        inside.sort_unstable();
        for v in inside {
            self.net.join(v, DOOR_TO_CENTRE_M, true);
        }
        ends.sort_unstable();
        ends.dedup();
        for v in ends {
            if degree.get(v) == Some(&1) && !self.net.join(v, PATH_END_TO_AREA_M, true) {
                self.join_to_other_path(v);
            }
        }
    }

    fn join_to_other_path(&mut self, v: usize) {
        let (level, p) = (self.net.vertices[v].level, self.net.vertices[v].xy);
        // The nearest path segment not ending at v.
        if let Some((link, _, _)) = self.net.nearest_walk(level, p, PATH_END_TO_PATH_M, false) {
            let l = &self.net.links[link];
            if l.a != v && l.b != v {
                self.net.join(v, PATH_END_TO_PATH_M, false);
            }
        }
    }

    /// The floors a node stands on: its own tags, else those of the ways it is on.
    fn node_floors(
        &self,
        node: i64,
        tags: &Tags,
        on_ways: &HashMap<i64, BTreeSet<i64>>,
    ) -> BTreeSet<i64> {
        if tags.get("level").is_some() || tags.get("repeat_on").is_some() {
            if let Some((floors, _)) = super::features::floors_of(tags) {
                return floors;
            }
        }
        on_ways
            .get(&node)
            .cloned()
            .unwrap_or_else(|| BTreeSet::from([0]))
    }

    /// Doors and entrances on walkable space, joined to its centre line.
    fn doors(&mut self, features: &[Feature]) {
        let on_ways = outline_floors(features);
        let mut doors: Vec<(i64, &Tags)> = self
            .data
            .nodes
            .iter()
            .filter(|(_, n)| n.tags.get("door").is_some() || n.tags.get("entrance").is_some())
            .map(|(&id, n)| (id, &n.tags))
            .collect();
        doors.sort_unstable_by_key(|(id, _)| *id);
        for (id, tags) in doors {
            let Some(xy) = self.xy(id) else { continue };
            for floor in self.node_floors(id, tags, &on_ways) {
                let reach = if self.on_walk_space(floor, xy, DOOR_ON_SPACE_M) {
                    DOOR_TO_CENTRE_M
                } else if tags.get("entrance").is_some() {
                    POINT_JOIN_M
                } else {
                    DOOR_ON_SPACE_M
                };
                // The door's node stands where a robot stops for it: on the corridor's
                // centre line in front of it (a door that is a path's own node is on the
                // path already). A robot reads the plate from there, as a visitor does.
                let v = match self.way_vertex.get(&(id, floor)) {
                    Some(&v) => v,
                    None => match self.net.attach(floor, xy, reach, false) {
                        Some(v) => v,
                        None => continue,
                    },
                };
                self.net.vertices[v].keep = true;
                self.net.vertices[v].portal = true;
                self.door_vertex.insert((id, floor), v);
                self.report.doors_joined += 1;
                if let Some(place) = entrance_place(tags) {
                    self.net.places.push((v, place));
                }
            }
        }
    }

    /// Rooms, shops and named halls become places.
    fn rooms(&mut self, features: &[Feature]) {
        // Doors of rooms that open on no corridor: the rooms they join (a suite).
        let mut rooms_of_door: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        let rooms: Vec<&Feature> = features.iter().filter(|f| f.role == Role::Room).collect();
        for (r, f) in rooms.iter().enumerate() {
            if let Shape::Area { outline, .. } = &f.shape {
                for &floor in &f.floors {
                    for &n in outline {
                        if self
                            .data
                            .nodes
                            .get(&n)
                            .is_some_and(|node| node.tags.get("door").is_some())
                        {
                            rooms_of_door.entry((n, floor)).or_default().push(r);
                        }
                    }
                }
            }
        }
        let mut portals_of: HashMap<(usize, i64), Vec<usize>> = HashMap::new();
        for (r, f) in rooms.iter().enumerate() {
            let Shape::Area { outline, .. } = &f.shape else {
                continue;
            };
            for &floor in &f.floors {
                let mut portals: Vec<usize> = outline
                    .iter()
                    .filter_map(|&n| self.door_vertex.get(&(n, floor)).copied())
                    .collect();
                portals.sort_unstable();
                portals.dedup();
                portals_of.insert((r, floor), portals);
            }
        }
        for (r, f) in rooms.iter().enumerate() {
            let Shape::Area { outline, polygon } = &f.shape else {
                continue;
            };
            let Some((name, aliases, category)) = place_of(&f.tags, Role::Room) else {
                self.report.unnamed_rooms += 1;
                continue;
            };
            for &floor in &f.floors {
                let mut portals = portals_of.get(&(r, floor)).cloned().unwrap_or_default();
                if portals.is_empty() {
                    // Through a neighbouring room that has a door on a corridor.
                    for &n in outline {
                        for &other in rooms_of_door.get(&(n, floor)).into_iter().flatten() {
                            if other != r {
                                portals.extend(
                                    portals_of
                                        .get(&(other, floor))
                                        .into_iter()
                                        .flatten()
                                        .copied(),
                                );
                            }
                        }
                    }
                    portals.sort_unstable();
                    portals.dedup();
                    if !portals.is_empty() {
                        self.report.rooms_through_other_rooms += 1;
                    }
                }
                if portals.is_empty() {
                    match self.doorless_door(outline, floor) {
                        Some(v) => {
                            portals.push(v);
                            self.report.rooms_without_doors_joined += 1;
                            if self.report.warnings.len() < 200 {
                                self.report.warnings.push(format!("{} ({name}, level {floor}): no door mapped; joined to the nearest corridor", f.label));
                            }
                        }
                        None => {
                            self.report.unconnected_rooms += 1;
                            if self.report.dropped.len() < 10_000 {
                                self.report.dropped.push(format!("{} ({name}, level {floor}): no door and no corridor within {DOORLESS_ROOM_M} m", f.label));
                            }
                            continue;
                        }
                    }
                }
                let inside = polygon.interior_point().map(|p| [p.x(), p.y()]);
                let Some(xy) = inside else { continue };
                let v = self.net.add_vertex(xy, floor);
                self.net.vertices[v].keep = true;
                for p in portals.into_iter().take(16) {
                    self.net.add_link(v, p, LinkKind::Portal, None);
                }
                self.mark_place(v, &name, &aliases, &category);
                self.report.rooms += 1;
            }
        }
        // Named halls and platforms: a place on their centre line.
        for f in features.iter().filter(|f| f.role == Role::WalkArea) {
            let Shape::Area { polygon, .. } = &f.shape else {
                continue;
            };
            let Some((name, aliases, category)) = place_of(&f.tags, Role::WalkArea) else {
                continue;
            };
            let Some(c) = polygon.interior_point() else {
                continue;
            };
            for &floor in &f.floors {
                if let Some(v) = self.net.attach(floor, [c.x(), c.y()], 200.0, true) {
                    self.net.vertices[v].keep = true;
                    self.mark_place(v, &name, &aliases, &category);
                }
            }
        }
    }

    /// A room with no door: a door made at the outline point nearest a corridor.
    fn doorless_door(&mut self, outline: &[i64], floor: i64) -> Option<usize> {
        let mut best: Option<([f64; 2], f64)> = None;
        for &n in outline {
            let Some(p) = self.xy(n) else { continue };
            if let Some((_, _, d)) = self.net.nearest_walk(floor, p, DOORLESS_ROOM_M, false) {
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((p, d));
                }
            }
        }
        let (p, _) = best?;
        let v = self.net.attach(floor, p, DOORLESS_ROOM_M, false)?;
        self.net.vertices[v].keep = true;
        self.net.vertices[v].portal = true;
        Some(v)
    }

    /// Named nodes (a shop, toilets, a ticket machine with a name) as places by the
    /// walkable space nearest them.
    fn point_places(&mut self) {
        let mut points: Vec<(i64, Tags)> = self
            .data
            .nodes
            .iter()
            .filter(|(_, n)| {
                let t = &n.tags;
                t.get("door").is_none()
                    && t.get("entrance").is_none()
                    && !t.is("highway", "elevator")
                    && (t.is("amenity", "toilets")
                        || ((t.has("shop") || t.has("amenity") || t.has("office"))
                            && t.get("name").is_some()))
            })
            .map(|(&id, n)| (id, n.tags.clone()))
            .collect();
        points.sort_unstable_by_key(|(id, _)| *id);
        for (id, tags) in points {
            let Some(xy) = self.xy(id) else { continue };
            let Some((name, aliases, category)) = place_of(&tags, Role::Room) else {
                continue;
            };
            let floors = self.node_floors(id, &tags, &HashMap::new());
            for floor in floors {
                let v = self.net.add_vertex(xy, floor);
                if self.net.join(v, POINT_JOIN_M, false) {
                    self.net.vertices[v].keep = true;
                    self.mark_place(v, &name, &aliases, &category);
                    self.report.point_places += 1;
                }
            }
        }
    }
}

/// The floors of the outlines each node is on (a door takes its room's floors).
fn outline_floors(features: &[Feature]) -> HashMap<i64, BTreeSet<i64>> {
    let mut floors: HashMap<i64, BTreeSet<i64>> = HashMap::new();
    for f in features {
        let refs = match &f.shape {
            Shape::Area { outline, .. } => outline,
            Shape::Line(refs) => refs,
        };
        if f.spans_floors {
            continue;
        }
        for &n in refs {
            floors
                .entry(n)
                .or_default()
                .extend(f.floors.iter().copied());
        }
    }
    floors
}

/// An entrance a visitor heads for (not an emergency exit), as a place.
fn entrance_place(tags: &Tags) -> Option<PlaceSpec> {
    let kind = tags.get("entrance")?;
    if matches!(kind, "emergency" | "service" | "staircase" | "no" | "exit") {
        return None;
    }
    let reference = tags
        .get("ref")
        .map(str::trim)
        .filter(|r| !r.is_empty() && r.len() <= 20);
    let name = match (
        tags.get("name")
            .map(str::trim)
            .filter(|n| !n.is_empty() && n.len() <= 120),
        kind,
        reference,
    ) {
        (Some(n), _, _) => n.to_string(),
        (None, "main", _) => "Main Entrance".to_string(),
        (None, _, Some(r)) => format!("Entrance {r}"),
        (None, _, None) => "Entrance".to_string(),
    };
    let mut aliases = Vec::new();
    if kind == "main" && name != "Main Entrance" {
        aliases.push("Main Entrance".to_string());
    }
    Some(PlaceSpec {
        name,
        aliases,
        category: "entrance".to_string(),
    })
}
