//! `sim-robot --fault blocked-corridor`: a fire door shut across the first corridor the
//! robot drives off along once the fault is due, a metre or two ahead of it, for good.
//! The door is a wall for the laser scan (the mission sees the corridor end) and for the
//! drive (the robot cannot pass it); the camera frames do not draw it.
//!
//! The simulator's own `blocked-corridor` (`sim::faults`) closes the plan's edge; this is
//! the same fault for a robot that knows no plan, met as a wall where the corridor went on.

use crate::floorplan::FloorPlan;
use crate::geometry::{wrap_deg, Pose2};

/// The door stands this far along the corridor from the junction it leaves...
pub(crate) const DOOR_FROM_JUNCTION_M: f64 = 3.5;
/// ...on corridors at least this long (a door needs a corridor both sides of it).
const MIN_CORRIDOR_M: f64 = 2.0 * DOOR_FROM_JUNCTION_M;
/// The robot has driven off along a corridor once it is this far along it (past the
/// junction's middle, where a servo move to a board may still turn it anywhere)...
const LEAVING_ALONG_M: [f64; 2] = [1.2, 2.6];
/// ...near its centre line...
const LEAVING_ACROSS_M: f64 = 0.7;
/// ...and heads along it within this angle.
const LEAVING_HEADING_DEG: f64 = 25.0;
/// The robot's centre stays this far from the door (its footprint).
pub(crate) const CLEARANCE_M: f64 = 0.4;

/// A shut door across one corridor of the plan.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FireDoor {
    /// The plan's edge it closes (the reverse edge is closed with it).
    pub edge: usize,
    pub level: i64,
    /// Its two ends, map frame: a wall across the corridor, wider than it.
    pub ends_m: [[f64; 2]; 2],
    centre_m: [f64; 2],
    /// Unit vector along the corridor, away from the junction the robot left.
    along: [f64; 2],
    half_width_m: f64,
}

impl FireDoor {
    /// The door for a robot at `pose` driving off along a corridor, if it is: a metre or
    /// two down one of a route node's walkable corridors and heading along it, the
    /// corridor long enough for a door, and with a way around it to `goal_nodes` (a door
    /// on the only way would cut the building in two, a test of nothing but giving up).
    pub(crate) fn ahead_of(
        plan: &FloorPlan,
        pose: &Pose2,
        goal_nodes: &[usize],
        corridor_width_m: f64,
    ) -> Option<FireDoor> {
        let node = plan.nearest_route_node(pose.x_m, pose.y_m, pose.level)?;
        let n = &plan.nodes[node];
        let heading_deg = pose.heading_rad.to_degrees();
        let (dx, dy) = (pose.x_m - n.x_m, pose.y_m - n.y_m);
        let edge = plan.outgoing_walkable(node).into_iter().find(|&e| {
            let Some(b) = plan.edge_bearing_deg(e) else {
                return false;
            };
            let (c, s) = (b.to_radians().cos(), b.to_radians().sin());
            let (along, across) = (dx * c + dy * s, -dx * s + dy * c);
            wrap_deg(b - heading_deg).abs() <= LEAVING_HEADING_DEG
                && (LEAVING_ALONG_M[0]..=LEAVING_ALONG_M[1]).contains(&along)
                && across.abs() <= LEAVING_ACROSS_M
                && plan.edges[e].length_m >= MIN_CORRIDOR_M
        })?;
        let end = plan.edge_end(edge);
        let mut closed: std::collections::BTreeSet<usize> = std::iter::once(edge).collect();
        closed.extend(plan.reverse_edge(edge));
        if !goal_nodes.is_empty() && !plan.distances_avoiding(goal_nodes, &closed)[node].is_finite()
        {
            return None;
        }
        // Along the corridor's first stretch (edges may bend), or straight to its end.
        let towards = plan.edges[edge]
            .points
            .get(1)
            .copied()
            .unwrap_or([plan.nodes[end].x_m, plan.nodes[end].y_m]);
        let (dx, dy) = (towards[0] - n.x_m, towards[1] - n.y_m);
        let length = dx.hypot(dy);
        if !(length.is_finite() && length > 1e-6) {
            return None;
        }
        let along = [dx / length, dy / length];
        let from_m = DOOR_FROM_JUNCTION_M.min(0.5 * length);
        let centre_m = [n.x_m + from_m * along[0], n.y_m + from_m * along[1]];
        let half_width_m = corridor_width_m / 2.0 + 0.5;
        let across = [-along[1], along[0]];
        Some(FireDoor {
            edge,
            level: pose.level,
            ends_m: [
                [
                    centre_m[0] - half_width_m * across[0],
                    centre_m[1] - half_width_m * across[1],
                ],
                [
                    centre_m[0] + half_width_m * across[0],
                    centre_m[1] + half_width_m * across[1],
                ],
            ],
            centre_m,
            along,
            half_width_m,
        })
    }

    /// Whether a step from `from` to `to` (map frame, on `level`) would take the robot's
    /// centre within [`CLEARANCE_M`] of the door, or through it, from either side.
    pub(crate) fn blocks(&self, level: i64, from: [f64; 2], to: [f64; 2]) -> bool {
        if level != self.level {
            return false;
        }
        let side = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - self.centre_m[0], p[1] - self.centre_m[1]);
            let along = dx * self.along[0] + dy * self.along[1];
            let across = -dx * self.along[1] + dy * self.along[0];
            (along, across)
        };
        let ((a0, _), (a1, c1)) = (side(from), side(to));
        if c1.abs() > self.half_width_m {
            return false;
        }
        let crosses = a0.signum() != a1.signum();
        let closer = a1.abs() < CLEARANCE_M && a1.abs() < a0.abs();
        crosses || closer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::parse_floor_plan;

    /// A square loop of corridors 20 m a side (a way around every corridor) and a spur
    /// with no way around.
    fn ring() -> FloorPlan {
        let node = |id: i64, x: f64, y: f64| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id},"frame":"map"}},"geometry":{{"type":"Point","coordinates":[{x},{y}]}}}}"#
            )
        };
        let edge = |id: i64, a: i64, b: i64, p: [f64; 2], q: [f64; 2]| {
            format!(
                r#"{{"type":"Feature","properties":{{"id":{id},"startid":{a},"endid":{b}}},"geometry":{{"type":"MultiLineString","coordinates":[[[{},{}],[{},{}]]]}}}}"#,
                p[0], p[1], q[0], q[1]
            )
        };
        // Edges are directed: each corridor is listed both ways, as in Nav2's graphs.
        let corridors = [
            (10, 1, 2, [0.0, 0.0], [20.0, 0.0]),
            (11, 2, 3, [20.0, 0.0], [20.0, 20.0]),
            (12, 3, 4, [20.0, 20.0], [0.0, 20.0]),
            (13, 4, 1, [0.0, 20.0], [0.0, 0.0]),
            (14, 1, 5, [0.0, 0.0], [-20.0, 0.0]),
        ];
        let mut features = vec![
            node(1, 0.0, 0.0),
            node(2, 20.0, 0.0),
            node(3, 20.0, 20.0),
            node(4, 0.0, 20.0),
            node(5, -20.0, 0.0),
        ];
        for (id, a, b, p, q) in corridors {
            features.push(edge(id, a, b, p, q));
            features.push(edge(id + 100, b, a, q, p));
        }
        let json = format!(
            r#"{{"type":"FeatureCollection","features":[{}]}}"#,
            features.join(",")
        );
        parse_floor_plan(&json, "ring").unwrap()
    }

    fn at(x_m: f64, y_m: f64, heading_deg: f64) -> Pose2 {
        Pose2 {
            x_m,
            y_m,
            heading_rad: heading_deg.to_radians(),
            level: 0,
        }
    }

    fn node_index(plan: &FloorPlan, id: i64) -> usize {
        plan.nodes.iter().position(|n| n.id == id).unwrap()
    }

    #[test]
    fn a_door_shuts_ahead_of_the_robot_driving_off_along_a_corridor() {
        let plan = ring();
        let goal = [node_index(&plan, 3)];
        // Still in the junction: a servo move may turn it anywhere.
        assert!(FireDoor::ahead_of(&plan, &at(0.5, 0.0, 0.0), &goal, 2.0).is_none());
        let door = FireDoor::ahead_of(&plan, &at(1.5, 0.2, 5.0), &goal, 2.0).unwrap();
        assert_eq!(plan.edges[door.edge].id, 10);
        assert!((door.centre_m[0] - 3.5).abs() < 1e-9 && door.centre_m[1].abs() < 1e-9);
        // The robot drives up to the door and no further, from either side.
        assert!(!door.blocks(0, [1.5, 0.0], [2.5, 0.0]));
        assert!(door.blocks(0, [2.5, 0.0], [3.2, 0.0]));
        assert!(door.blocks(0, [3.4, 0.0], [3.6, 0.0]));
        assert!(door.blocks(0, [5.0, 0.5], [3.7, 0.5]));
        // Backing away is always allowed, and so is the next corridor over.
        assert!(!door.blocks(0, [3.2, 0.0], [3.0, 0.0]));
        assert!(!door.blocks(0, [2.0, 5.0], [4.0, 5.0]));
        assert!(!door.blocks(1, [3.4, 0.0], [3.6, 0.0]));
    }

    #[test]
    fn no_door_where_the_robot_is_not_leaving_a_junction_or_there_is_no_way_around() {
        let plan = ring();
        let goal = [node_index(&plan, 5)];
        // Mid-corridor, off the corridor's line, or heading across it.
        assert!(FireDoor::ahead_of(&plan, &at(10.0, 0.0, 0.0), &goal, 2.0).is_none());
        assert!(FireDoor::ahead_of(&plan, &at(1.5, 1.5, 0.0), &goal, 2.0).is_none());
        assert!(FireDoor::ahead_of(&plan, &at(1.5, 0.0, 90.0), &goal, 2.0).is_none());
        // The spur to node 5 is the only way there.
        assert!(FireDoor::ahead_of(&plan, &at(-1.5, 0.0, 180.0), &goal, 2.0).is_none());
        // Without a goal any corridor may be closed.
        assert!(FireDoor::ahead_of(&plan, &at(-1.5, 0.0, 180.0), &[], 2.0).is_some());
    }
}
