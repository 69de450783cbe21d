//! What a run's MCAP draws as `visualization_msgs/MarkerArray`: the floor plan (map frame),
//! the boards the robot read with what it read (odometry frame, where its own sensors put
//! them) and the robot's own topo-semantic map (odometry frame).

use super::{level_pose, replacing, LEVEL_HEIGHT_M};
use crate::cue::Cue;
use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use crate::ros_msgs::{
    ColorRgba, Header, Marker, MarkerArray, Point, Pose, Quaternion, Time, Vector3,
};
use crate::topomap::{TopoEdge, TopoMap, TopoNode};
use crate::world::{SignPlane, SignReading, SignSighting};
use petgraph::visit::EdgeRef;
use std::collections::BTreeMap;

const CORRIDOR: ColorRgba = ColorRgba::rgba(0.55, 0.6, 0.65, 1.0);
const LEVEL_LINK: ColorRgba = ColorRgba::rgba(0.95, 0.6, 0.1, 1.0);
const WALL: ColorRgba = ColorRgba::rgba(0.2, 0.2, 0.25, 1.0);
const PLACE: ColorRgba = ColorRgba::rgba(1.0, 1.0, 1.0, 1.0);
const PLAN_BOARD: ColorRgba = ColorRgba::rgba(0.15, 0.3, 0.8, 0.8);
const READ_BOARD: ColorRgba = ColorRgba::rgba(0.1, 0.75, 0.3, 0.9);
const FAILED_READ: ColorRgba = ColorRgba::rgba(0.85, 0.2, 0.2, 0.9);
const READ_TEXT: ColorRgba = ColorRgba::rgba(0.85, 1.0, 0.85, 1.0);
const PATH: ColorRgba = ColorRgba::rgba(0.95, 0.85, 0.2, 1.0);
const JUNCTION: ColorRgba = ColorRgba::rgba(0.9, 0.4, 0.9, 1.0);

/// The most nodes the belief's mass is drawn on (the most probable).
const MAX_MASS_NODES: usize = 2000;

/// The most boards a run's `/signnav/boards` keeps (each message carries them all).
const MAX_BOARDS: usize = 1000;
/// The most tracked boards whose last plane is remembered until they are read.
const MAX_TRACKED: usize = 10_000;

fn marker(stamp: Time, frame: &str, ns: &str, id: usize, kind: i32) -> Marker {
    Marker {
        header: Header {
            stamp,
            frame_id: frame.into(),
        },
        ns: ns.into(),
        id: i32::try_from(id).unwrap_or(i32::MAX),
        r#type: kind,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: Vector3 {
            x: 1.0,
            y: 1.0,
            z: 1.0,
        },
        ..Default::default()
    }
}

fn point(x: f64, y: f64, level: i64) -> Point {
    Point {
        x,
        y,
        z: level as f64 * LEVEL_HEIGHT_M,
    }
}

fn text(
    stamp: Time,
    frame: &str,
    ns: &str,
    id: usize,
    at: Point,
    height_m: f64,
    words: String,
) -> Marker {
    let mut m = marker(stamp, frame, ns, id, Marker::TEXT_VIEW_FACING);
    m.pose.position = at;
    m.scale.z = height_m;
    m.color = PLACE;
    m.text = words;
    m
}

/// A cue as a board would say it: the place and its arrows.
pub(super) fn cue_words(cue: &Cue) -> String {
    let arrows: Vec<&str> = cue.dir.iter().map(|d| d.label()).collect();
    if arrows.is_empty() {
        cue.place.clone()
    } else {
        format!("{} ({})", cue.place, arrows.join(", "))
    }
}

/// The floor plan in the map frame: corridors, lift and stairs links, walls, place names,
/// and the boards it hangs with what they say.
pub(super) fn floor_plan(plan: &FloorPlan, stamp: Time) -> MarkerArray {
    let mut markers = Vec::new();
    let (mut corridors, mut links) = (
        marker(stamp, "map", "corridors", 0, Marker::LINE_LIST),
        marker(stamp, "map", "level_links", 0, Marker::LINE_LIST),
    );
    corridors.scale.x = 0.15;
    corridors.color = CORRIDOR;
    links.scale.x = 0.25;
    links.color = LEVEL_LINK;
    for (e, edge) in plan.edges.iter().enumerate() {
        if !edge.walkable {
            continue;
        }
        let (a, b) = (
            &plan.nodes[plan.edge_start(e)],
            &plan.nodes[plan.edge_end(e)],
        );
        if a.level != b.level {
            links.points.push(point(a.x_m, a.y_m, a.level));
            links.points.push(point(b.x_m, b.y_m, b.level));
            continue;
        }
        for pair in edge.points.windows(2) {
            corridors
                .points
                .push(point(pair[0][0], pair[0][1], a.level));
            corridors
                .points
                .push(point(pair[1][0], pair[1][1], a.level));
        }
    }
    let mut walls = marker(stamp, "map", "walls", 0, Marker::LINE_LIST);
    walls.scale.x = 0.1;
    walls.color = WALL;
    for wall in &plan.walls {
        for pair in wall.points.windows(2) {
            walls.points.push(point(pair[0][0], pair[0][1], wall.level));
            walls.points.push(point(pair[1][0], pair[1][1], wall.level));
        }
    }
    markers.extend(
        [corridors, links, walls]
            .into_iter()
            .filter(|m| !m.points.is_empty()),
    );
    for (i, place) in plan.places.iter().enumerate() {
        let node = &plan.nodes[place.node];
        let at = point(node.x_m, node.y_m, node.level);
        markers.push(text(stamp, "map", "places", i, at, 0.6, place.name.clone()));
    }
    for (i, sign) in plan.signs.iter().enumerate() {
        let mut board = marker(stamp, "map", "plan_boards", i, Marker::CUBE);
        board.pose = Pose {
            position: Point {
                x: sign.x_m,
                y: sign.y_m,
                z: sign.level as f64 * LEVEL_HEIGHT_M + sign.height_m,
            },
            orientation: Quaternion::from_yaw(sign.facing_deg.to_radians()),
        };
        board.scale = Vector3 {
            x: 0.05,
            y: sign.size_m[0].max(0.05),
            z: sign.size_m[1].max(0.05),
        };
        board.color = PLAN_BOARD;
        markers.push(board);
        let words: Vec<String> = sign.cues.iter().map(cue_words).collect();
        let mut said = text(
            stamp,
            "map",
            "plan_board_text",
            i,
            Point {
                z: sign.level as f64 * LEVEL_HEIGHT_M + sign.height_m + sign.size_m[1] / 2.0 + 0.3,
                ..point(sign.x_m, sign.y_m, 0)
            },
            0.25,
            words.join("\n"),
        );
        said.color = ColorRgba::rgba(0.7, 0.8, 1.0, 1.0);
        markers.push(said);
    }
    replacing(stamp, "map", markers)
}

/// The boards the robot read, where its sensors put them (odometry frame): each a panel
/// with what was read above it (red where the read failed).
#[derive(Default)]
pub(super) struct BoardsRead {
    /// The last plane seen of each tracked board, by tracker id.
    planes: BTreeMap<i64, SignPlane>,
    read: Vec<(i64, SignPlane, Result<Vec<String>, String>)>,
}

impl BoardsRead {
    pub(super) fn seen(&mut self, signs: &[SignSighting]) {
        for sign in signs {
            if self.planes.len() >= MAX_TRACKED && !self.planes.contains_key(&sign.track_id) {
                continue;
            }
            self.planes.insert(sign.track_id, sign.plane.clone());
        }
    }

    /// A board read: every board read so far, as one array (`None` for a board never seen).
    pub(super) fn read(
        &mut self,
        track_id: i64,
        result: &Result<SignReading, String>,
        stamp: Time,
    ) -> Option<MarkerArray> {
        let plane = self.planes.get(&track_id)?.clone();
        let said = match result {
            Ok(reading) => Ok(reading.cues.iter().map(cue_words).collect()),
            Err(e) => Err(e.clone()),
        };
        self.read.retain(|(id, _, _)| *id != track_id);
        if self.read.len() >= MAX_BOARDS {
            self.read.drain(..1);
        }
        self.read.push((track_id, plane, said));
        let mut markers = Vec::new();
        for (i, (id, plane, said)) in self.read.iter().enumerate() {
            let facing = plane.normal[1].atan2(plane.normal[0]);
            let mut board = marker(stamp, "odom", "boards", i, Marker::CUBE);
            board.pose = Pose {
                position: Point {
                    x: plane.centroid_m[0],
                    y: plane.centroid_m[1],
                    z: plane.centroid_m[2],
                },
                orientation: Quaternion::from_yaw(facing),
            };
            board.scale = Vector3 {
                x: 0.05,
                y: plane.width_m.max(0.05),
                z: plane.height_m.max(0.05),
            };
            board.color = if said.is_ok() {
                READ_BOARD
            } else {
                FAILED_READ
            };
            markers.push(board);
            let words = match said {
                Ok(lines) if lines.is_empty() => format!("board {id}: nothing read"),
                Ok(lines) => format!("board {id}\n{}", lines.join("\n")),
                Err(e) => format!("board {id}: not read ({e})"),
            };
            let at = Point {
                x: plane.centroid_m[0],
                y: plane.centroid_m[1],
                z: plane.centroid_m[2] + plane.height_m / 2.0 + 0.4,
            };
            let mut label = text(stamp, "odom", "board_text", i, at, 0.3, words);
            label.color = READ_TEXT;
            markers.push(label);
        }
        Some(replacing(stamp, "odom", markers))
    }
}

/// The robot's own topo-semantic map (odometry frame): the way it walked through its
/// keyframes, its junctions, the viewpoints it read boards from and the places each named.
pub(super) fn topo_map(map: &TopoMap, stamp: Time) -> MarkerArray {
    let mut markers = Vec::new();
    let mut path = marker(stamp, "odom", "topo_path", 0, Marker::LINE_STRIP);
    path.scale.x = 0.2;
    path.color = PATH;
    for node in map.graph.node_weights() {
        if let TopoNode::Keyframe { odometry, .. } = node {
            path.points
                .push(point(odometry.x_m, odometry.y_m, odometry.level));
        }
    }
    let file = map.to_file();
    let mut junctions = marker(stamp, "odom", "topo_junctions", 0, Marker::SPHERE_LIST);
    junctions.scale = Vector3 {
        x: 0.6,
        y: 0.6,
        z: 0.6,
    };
    junctions.color = JUNCTION;
    junctions.points = file
        .junctions
        .iter()
        .map(|j| point(j.x_m, j.y_m, j.level))
        .collect();
    markers.extend(
        [path, junctions]
            .into_iter()
            .filter(|m| !m.points.is_empty()),
    );
    for node in map.graph.node_indices() {
        let TopoNode::Sign {
            track_id,
            viewpoint,
            facing_deg,
            ..
        } = &map.graph[node]
        else {
            continue;
        };
        let mut arrow = marker(stamp, "odom", "topo_signs", node.index(), Marker::ARROW);
        arrow.pose = level_pose(Pose2 {
            heading_rad: facing_deg.to_radians(),
            ..*viewpoint
        });
        arrow.scale = Vector3 {
            x: 1.0,
            y: 0.15,
            z: 0.15,
        };
        arrow.color = READ_BOARD;
        markers.push(arrow);
        let named: Vec<String> = map
            .graph
            .edges(node)
            .filter(|e| matches!(e.weight(), TopoEdge::Names { .. }))
            .filter_map(|e| match &map.graph[e.target()] {
                TopoNode::Place {
                    name,
                    floor_plan_place,
                    ..
                } => Some(match floor_plan_place {
                    Some(p) if p != name => format!("{name} = {p}"),
                    _ => name.clone(),
                }),
                _ => None,
            })
            .collect();
        let mut at = level_pose(*viewpoint).position;
        at.z += 1.2;
        let words = format!("board {track_id}: {}", named.join(", "));
        markers.push(text(
            stamp,
            "odom",
            "topo_sign_text",
            node.index(),
            at,
            0.3,
            words,
        ));
    }
    replacing(stamp, "odom", markers)
}

/// The belief's mass on each node (map frame): a sphere per node, from faint blue for
/// little mass to solid red for the most, the most probable `MAX_MASS_NODES` drawn.
pub(super) fn belief_mass(
    plan: &FloorPlan,
    snapshot: &crate::mission::BeliefSnapshot,
    stamp: Time,
) -> MarkerArray {
    let mut spheres = marker(stamp, "map", "belief_mass", 0, Marker::SPHERE_LIST);
    spheres.scale = Vector3 {
        x: 0.5,
        y: 0.5,
        z: 0.5,
    };
    spheres.color = ColorRgba::rgba(1.0, 1.0, 1.0, 1.0);
    let most = snapshot
        .node_mass
        .iter()
        .map(|(_, p)| *p)
        .fold(0.0_f64, f64::max)
        .max(1e-9);
    for &(node, mass) in snapshot.node_mass.iter().take(MAX_MASS_NODES) {
        let Some(n) = plan.nodes.get(node) else {
            continue;
        };
        let share = (mass / most).clamp(0.0, 1.0) as f32;
        spheres.points.push(point(n.x_m, n.y_m, n.level));
        spheres.colors.push(ColorRgba::rgba(
            share,
            0.2,
            1.0 - share,
            0.25 + 0.75 * share,
        ));
    }
    let markers = if spheres.points.is_empty() {
        Vec::new()
    } else {
        vec![spheres]
    };
    replacing(stamp, "map", markers)
}
