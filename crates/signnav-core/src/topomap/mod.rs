//! The robot's topo-semantic map: what it has learnt on this mission. Keyframes where it
//! stood at junctions, the signs it read there, the places those signs name (linked to
//! floor-plan places by fuzzy name matching, score kept), and the localization belief
//! against the floor plan.

pub mod belief;
pub(crate) mod junctions;

use crate::cue::{Cue, Directions};
use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TopoNode {
    /// The robot at a junction (odometry frame).
    Keyframe { t_s: f64, odometry: Pose2 },
    /// A sign read from a viewpoint (odometry frame).
    Sign {
        t_s: f64,
        track_id: i64,
        viewpoint: Pose2,
        facing_deg: f64,
    },
    /// A place named on a sign.
    Place {
        name: String,
        /// The floor-plan place it was matched to, and the match score.
        floor_plan_place: Option<String>,
        match_score: Option<f64>,
    },
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TopoEdge {
    /// Walked from one keyframe to the next.
    Travel { distance_m: f64 },
    /// Read this sign from there.
    Read { distance_m: f64 },
    /// The sign names the place in these world (odometry-frame) bearings; `confidence` is
    /// the parser's (vote share; 1 for a single reading).
    Names {
        dir: Directions,
        bearings_deg: Vec<f64>,
        confidence: f64,
    },
}

/// A pose to the millimetre and the milliradian: the map file holds what odometry can
/// tell, not float noise.
fn rounded(p: Pose2) -> Pose2 {
    let mm = |v: f64| (v * 1000.0).round() / 1000.0;
    Pose2 {
        x_m: mm(p.x_m),
        y_m: mm(p.y_m),
        heading_rad: mm(p.heading_rad),
        level: p.level,
    }
}

#[derive(Default)]
pub struct TopoMap {
    pub graph: DiGraph<TopoNode, TopoEdge>,
    /// The junctions the robot recognised and the ways between them.
    pub junctions: junctions::JunctionMemory,
    places: BTreeMap<String, NodeIndex>,
    last_keyframe: Option<NodeIndex>,
}

/// The map as written by `--map-out`.
#[derive(Serialize)]
pub struct TopoMapFile<'a> {
    pub format: &'static str,
    pub version: u32,
    pub nodes: Vec<&'a TopoNode>,
    pub edges: Vec<TopoMapEdge<'a>>,
    /// The robot's own junctions (odometry frame), with the ways it saw, took, found
    /// blocked, and where they led.
    pub junctions: &'a [junctions::Junction],
}

#[derive(Serialize)]
pub struct TopoMapEdge<'a> {
    pub from: usize,
    pub to: usize,
    #[serde(flatten)]
    pub edge: &'a TopoEdge,
}

impl TopoMap {
    /// The map with the mission's junction memory attached (for `--map-out`).
    pub fn with_junctions(mut self, junctions: junctions::JunctionMemory) -> TopoMap {
        self.junctions = junctions;
        self
    }

    pub fn add_keyframe(&mut self, t_s: f64, odometry: Pose2) {
        let odometry = rounded(odometry);
        let k = self.graph.add_node(TopoNode::Keyframe { t_s, odometry });
        if let Some(prev) = self.last_keyframe {
            if let TopoNode::Keyframe { odometry: p, .. } = &self.graph[prev] {
                let distance_m = p.distance_to(odometry.x_m, odometry.y_m);
                self.graph
                    .add_edge(prev, k, TopoEdge::Travel { distance_m });
            }
        }
        self.last_keyframe = Some(k);
    }

    /// Adds a read sign and the places it names; `cues` carry odometry-frame bearings.
    pub fn add_sign(
        &mut self,
        plan: Option<&FloorPlan>,
        t_s: f64,
        track_id: i64,
        viewpoint: Pose2,
        facing_deg: f64,
        cues: &[(Cue, Vec<f64>)],
    ) {
        let viewpoint = rounded(viewpoint);
        let s = self.graph.add_node(TopoNode::Sign {
            t_s,
            track_id,
            viewpoint,
            facing_deg,
        });
        if let Some(k) = self.last_keyframe {
            if let TopoNode::Keyframe { odometry, .. } = &self.graph[k] {
                let distance_m = odometry.distance_to(viewpoint.x_m, viewpoint.y_m);
                self.graph.add_edge(k, s, TopoEdge::Read { distance_m });
            }
        }
        for (cue, bearings) in cues {
            let key = crate::cue::normalize_place_name(&cue.place);
            let place = match self.places.get(&key) {
                Some(&p) => p,
                None => {
                    let matched = plan.and_then(|plan| {
                        plan.find_place(&cue.place)
                            .map(|(p, score)| (plan.places[p].name.clone(), score))
                    });
                    let p = self.graph.add_node(TopoNode::Place {
                        name: cue.place.clone(),
                        floor_plan_place: matched.as_ref().map(|m| m.0.clone()),
                        match_score: matched.map(|m| (m.1 * 1000.0).round() / 1000.0),
                    });
                    self.places.insert(key, p);
                    p
                }
            };
            self.graph.add_edge(
                s,
                place,
                TopoEdge::Names {
                    dir: cue.dir.clone(),
                    bearings_deg: bearings.clone(),
                    confidence: 1.0,
                },
            );
        }
    }

    pub fn to_file(&self) -> TopoMapFile<'_> {
        TopoMapFile {
            format: "signnav-topomap",
            version: 2,
            nodes: self.graph.node_weights().collect(),
            edges: self
                .graph
                .edge_references()
                .map(|e| TopoMapEdge {
                    from: e.source().index(),
                    to: e.target().index(),
                    edge: e.weight(),
                })
                .collect(),
            junctions: &self.junctions.junctions,
        }
    }
}
