//! What a world adapter that knows the floor plan (the simulator) works out from it: where
//! on the plan the robot is, the openings of a node, the scan ways paired with the plan's
//! edges. The core never calls these, and the ROS bridge, which knows no plan, does not
//! either; they live on the world side of the boundary for that reason.

use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use crate::world::{Location, Opening};

/// Why a `TakeOpening` names no edge from where the robot is (the motion is blocked).
/// The messages do not repeat the handle: a motion's reason reaches the core's report,
/// and handles are opaque (`tests/sensor_boundary.rs` scrambles them).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OpeningRefused {
    #[error("that opening is no way through (a recess or a wall)")]
    NoWayThrough { opening: u64 },
    #[error("that opening is not one seen at this junction")]
    NotSeenHere { opening: u64 },
    #[error("the robot is not at that opening")]
    NotAtOpening { opening: u64 },
}

/// Where an adapter that knows the floor plan has the robot. Never sent to the core,
/// which gets a [`Location`] without indices.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanPosition {
    Node(usize),
    Edge { edge: usize, along_m: f64 },
    OffGraph,
}

impl PlanPosition {
    /// The route nodes around the robot (where a detour leaving from here may
    /// rejoin); `None` off the graph.
    pub fn around(&self, plan: &FloorPlan) -> Option<Vec<usize>> {
        match *self {
            PlanPosition::Node(node) => Some(vec![node]),
            PlanPosition::Edge { edge, .. } => {
                Some(vec![plan.edge_start(edge), plan.edge_end(edge)])
            }
            PlanPosition::OffGraph => None,
        }
    }
}

/// An opening shown to the core with the edge it is (`None`: no way through).
pub type ShownOpening = (Option<usize>, Opening);

/// The adapter's side of opening handles: the openings it showed at a junction
/// (each with its edge, `None` for one that is no way through), and the corridor
/// being walked with the handle it was taken by. Handles come from one counter, in
/// bearing order at each junction, so they say nothing about the plan's numbering,
/// and a stale one is recognisably stale.
#[derive(Clone, Debug)]
pub struct OpeningHandles {
    shown: Option<(usize, Vec<ShownOpening>)>,
    walking: Option<(u64, usize)>,
    next_handle: u64,
}

impl Default for OpeningHandles {
    fn default() -> Self {
        OpeningHandles {
            shown: None,
            walking: None,
            next_handle: 1,
        }
    }
}

impl OpeningHandles {
    /// What was shown at `node`, if it was the last junction shown.
    pub fn shown_at(&self, node: usize) -> Option<Vec<Opening>> {
        self.shown
            .as_ref()
            .filter(|(at, _)| *at == node)
            .map(|(_, v)| v.iter().map(|(_, o)| o.clone()).collect())
    }

    /// Shows `openings` at `node`: sorts them by bearing and gives them handles.
    pub fn show(
        &mut self,
        node: usize,
        mut openings: Vec<(Option<usize>, Opening)>,
    ) -> Vec<Opening> {
        sort_by_bearing(&mut openings);
        for (_, o) in openings.iter_mut() {
            o.handle = self.next_handle;
            self.next_handle += 1;
        }
        let out = openings.iter().map(|(_, o)| o.clone()).collect();
        self.shown = Some((node, openings));
        out
    }

    /// The core's view of `position`.
    pub fn location(&self, position: &PlanPosition) -> Location {
        match (position, self.walking) {
            (PlanPosition::Node(_), _) => Location::Junction,
            (PlanPosition::Edge { along_m, .. }, Some((opening, _))) => Location::Corridor {
                opening,
                along_m: (along_m * 1000.0).round() / 1000.0,
            },
            _ => Location::OffRoute,
        }
    }

    /// The edge `TakeOpening { opening }` means from `position`, or why it means none.
    pub fn resolve(&self, position: &PlanPosition, opening: u64) -> Result<usize, OpeningRefused> {
        match (position, self.walking) {
            (PlanPosition::Edge { .. }, Some((handle, edge))) if handle == opening => Ok(edge),
            (PlanPosition::Node(node), _) => {
                let shown = self
                    .shown
                    .as_ref()
                    .filter(|(at, _)| at == node)
                    .and_then(|(_, v)| v.iter().find(|(_, o)| o.handle == opening));
                match shown {
                    Some((Some(edge), _)) => Ok(*edge),
                    Some((None, _)) => Err(OpeningRefused::NoWayThrough { opening }),
                    None => Err(OpeningRefused::NotSeenHere { opening }),
                }
            }
            _ => Err(OpeningRefused::NotAtOpening { opening }),
        }
    }

    /// The robot set off along `edge` through `opening`: the junction's handles are
    /// spent, that one stays valid for resuming the corridor.
    pub fn walk(&mut self, opening: u64, edge: usize) {
        self.walking = Some((opening, edge));
        self.shown = None;
    }

    /// The edge being walked, if any.
    pub fn walking_edge(&self) -> Option<usize> {
        self.walking.map(|(_, e)| e)
    }

    /// The robot reached a junction or left the corridors: every handle is spent.
    pub fn moved_on(&mut self) {
        self.walking = None;
        self.shown = None;
    }
}

/// Corridors leaving `node` with the walkable edge each one is, bearings turned by
/// `odom_from_map_deg` into the odometry frame; handles are given by
/// [`OpeningHandles::show`].
pub fn openings(plan: &FloorPlan, node: usize, odom_from_map_deg: f64) -> Vec<(usize, Opening)> {
    let level = plan.nodes[node].level;
    let mut out: Vec<(usize, Opening)> = plan
        .outgoing_walkable(node)
        .into_iter()
        .map(|e| {
            (
                e,
                Opening {
                    handle: 0,
                    bearing_deg: plan
                        .edge_bearing_deg(e)
                        .map(|b| crate::geometry::wrap_deg(b + odom_from_map_deg)),
                    width_m: 2.0,
                    level_change: plan.nodes[plan.edge_end(e)].level - level,
                },
            )
        })
        .collect();
    // In bearing order, so noise drawn per opening does not depend on the plan's
    // edge numbering.
    sort_by_bearing(&mut out);
    out
}

/// Ways in a scan pair with the plan's edge when their bearings are this close (the
/// scan's bearing is the corridor mouth's middle, the edge's its first leg).
const SCAN_EDGE_MATCH_DEG: f64 = 30.0;

/// The ways a laser scan read (`read`, bearings from the robot's heading
/// `odometry_heading_deg` in the odometry frame) as openings, each paired with the
/// nearest true edge (`truth`, from [`openings`]) within [`SCAN_EDGE_MATCH_DEG`], so
/// taking it drives that corridor. A way with no edge is a false one (taking it ends
/// blocked); an edge with no way is missed (two edges leaving at one bearing show as
/// one way). Lifts and stairs are not in a 2D scan: they stay the plan's shaft
/// openings, as a robot sees the lift doors.
pub fn pair_scan_ways(
    truth: &[(usize, Opening)],
    read: &crate::perception::scan::ScanReading,
    odometry_heading_deg: f64,
) -> Vec<ShownOpening> {
    let ways: Vec<Opening> = read
        .openings
        .iter()
        .map(|w| Opening {
            handle: 0,
            bearing_deg: Some(crate::geometry::wrap_deg(
                w.bearing_deg + odometry_heading_deg,
            )),
            width_m: w.width_m,
            level_change: 0,
        })
        .collect();
    // Pair ways and edges nearest first, each at most once.
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (w, way) in ways.iter().enumerate() {
        for (t, (_, o)) in truth.iter().enumerate() {
            if let (0, Some(a), Some(b)) = (o.level_change, way.bearing_deg, o.bearing_deg) {
                let d = crate::geometry::bearing_difference_deg(a, b);
                if d <= SCAN_EDGE_MATCH_DEG {
                    pairs.push((d, w, t));
                }
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut edge_of_way: Vec<Option<usize>> = vec![None; ways.len()];
    let mut used = vec![false; truth.len()];
    for (_, w, t) in pairs {
        if edge_of_way[w].is_none() && !used[t] {
            edge_of_way[w] = Some(truth[t].0);
            used[t] = true;
        }
    }
    let mut out: Vec<ShownOpening> = edge_of_way.into_iter().zip(ways).collect();
    out.extend(
        truth
            .iter()
            .filter(|(_, o)| o.level_change != 0)
            .map(|(e, o)| (Some(*e), o.clone())),
    );
    out
}

/// Bearing order (shafts last, by level change), the order handles are given in.
fn sort_by_bearing<T>(openings: &mut [(T, Opening)]) {
    openings.sort_by(|(_, a), (_, b)| {
        let key = |o: &Opening| (o.bearing_deg.is_none(), o.level_change);
        key(a).cmp(&key(b)).then(
            a.bearing_deg
                .unwrap_or(0.0)
                .total_cmp(&b.bearing_deg.unwrap_or(0.0)),
        )
    });
}

/// Route nodes a servo detour may rejoin at: the nodes `around` and their
/// neighbours, sorted.
pub fn rejoin_candidates(plan: &FloorPlan, around: &[usize]) -> Vec<usize> {
    let mut c = around.to_vec();
    for &n in around {
        c.extend(
            plan.outgoing_walkable(n)
                .into_iter()
                .map(|e| plan.edge_end(e)),
        );
    }
    c.sort_unstable();
    c.dedup();
    c
}

/// The candidate nearest `pose` on its level (ties by id), else the nearest route
/// node on that level.
pub fn nearest_rejoin_node(plan: &FloorPlan, candidates: &[usize], pose: &Pose2) -> Option<usize> {
    candidates
        .iter()
        .copied()
        .filter(|&n| plan.nodes[n].level == pose.level)
        .min_by(|&a, &b| {
            let (na, nb) = (&plan.nodes[a], &plan.nodes[b]);
            pose.distance_to(na.x_m, na.y_m)
                .total_cmp(&pose.distance_to(nb.x_m, nb.y_m))
                .then(na.id.cmp(&nb.id))
        })
        .or_else(|| plan.nearest_route_node(pose.x_m, pose.y_m, pose.level))
}
