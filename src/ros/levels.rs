//! Lifts and stairs over ROS 2: how the mission asks the robot to change level, and how
//! the robot says which level changes it can make where it stands and when it arrived.
//!
//! A 2D scan shows no lift, and ROS has no standard lift interface a single robot can
//! use without a fleet manager, so signnav defines a small one (docs/FORMATS.md section
//! 6), JSON in `std_msgs/String` so any robot can speak it from a few lines of Python:
//! - the robot publishes [`LevelState`] on `/signnav/level_state` (a few times a second,
//!   and at once when a ride starts or ends): its level, the lifts and stairs it can take
//!   from where it stands (from its own lift integration, or a lift call panel it sees),
//!   and how the last request went;
//! - the mission publishes [`LevelRequest`] on `/signnav/level_request` to take one of
//!   them; the robot answers `moving`, then `arrived` (or `refused`, with a reason) for
//!   that request id.
//!
//! `sim-robot` plays the robot's side from the floor plan (lift and stairs edges at the
//! node it stands at; a ride takes the edge's travel cost at 1 m/s).

use crate::floorplan::FloorPlan;
use serde::{Deserialize, Serialize};

pub(crate) const LEVEL_STATE_TOPIC: &str = "/signnav/level_state";
pub(crate) const LEVEL_REQUEST_TOPIC: &str = "/signnav/level_request";
/// The two level topics (state, request), reliable `std_msgs/String`, as both sides
/// of the interface declare them.
pub(crate) fn level_topics(
    node: &ros2_client::Node,
) -> Result<
    (
        ros2_client::dds::rustdds::Topic,
        ros2_client::dds::rustdds::Topic,
    ),
    super::RosError,
> {
    let reliable = ros2_client::QosProfile::publisher_default();
    let strings = |name| super::topic(node, name, "std_msgs", "String", &reliable);
    Ok((strings(LEVEL_STATE_TOPIC)?, strings(LEVEL_REQUEST_TOPIC)?))
}

/// Messages longer than this are refused (a state lists a handful of ways).
pub(crate) const MAX_LEVEL_MESSAGE_BYTES: usize = 64 * 1024;
/// Level ways listed at most in one state.
pub(crate) const MAX_LEVEL_WAYS: usize = 32;

/// A lift or stairs the robot can take from where it stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct LevelWay {
    /// Levels it changes by (+1: one floor up).
    pub level_change: i64,
    /// Which way its door or first step lies, odometry frame, degrees; absent for a
    /// lift the robot stands in front of.
    #[serde(default)]
    pub bearing_deg: Option<f64>,
    /// `lift` or `stairs` (for people reading the topic).
    #[serde(default)]
    pub kind: String,
}

/// How a level request went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RidePhase {
    Moving,
    Arrived,
    Refused,
}

/// The robot's side: published on [`LEVEL_STATE_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct LevelState {
    /// The robot's floor (its own numbering).
    pub level: i64,
    /// Lifts and stairs it can take from where it stands now.
    #[serde(default)]
    pub ways_here: Vec<LevelWay>,
    /// The last request it heard, and how it went.
    #[serde(default)]
    pub request_id: Option<u64>,
    #[serde(default)]
    pub phase: Option<RidePhase>,
    #[serde(default)]
    pub reason: Option<String>,
}

/// The mission's side: published on [`LEVEL_REQUEST_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct LevelRequest {
    pub request_id: u64,
    pub level_change: i64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub(crate) enum LevelMessageError {
    #[error("level message of {0} bytes (at most {MAX_LEVEL_MESSAGE_BYTES})")]
    TooLong(usize),
    #[error("level message is not valid JSON of its kind: {0}")]
    Json(String),
    #[error("level message lists {0} ways (at most {MAX_LEVEL_WAYS})")]
    TooManyWays(usize),
    #[error("level change {0} in a level message (a lift or stairs goes 1 to 20 levels)")]
    LevelChange(i64),
}

fn check_level_change(change: i64) -> Result<(), LevelMessageError> {
    if change == 0 || change.abs() > 20 {
        return Err(LevelMessageError::LevelChange(change));
    }
    Ok(())
}

/// A state as a robot published it, checked: bounded, finite bearings, sane changes.
pub(crate) fn parse_state(text: &str) -> Result<LevelState, LevelMessageError> {
    if text.len() > MAX_LEVEL_MESSAGE_BYTES {
        return Err(LevelMessageError::TooLong(text.len()));
    }
    let mut state: LevelState =
        serde_json::from_str(text).map_err(|e| LevelMessageError::Json(e.to_string()))?;
    if state.ways_here.len() > MAX_LEVEL_WAYS {
        return Err(LevelMessageError::TooManyWays(state.ways_here.len()));
    }
    for way in &mut state.ways_here {
        check_level_change(way.level_change)?;
        way.bearing_deg = way.bearing_deg.filter(|b| b.is_finite());
    }
    Ok(state)
}

/// A request as the mission published it, checked.
pub(crate) fn parse_request(text: &str) -> Result<LevelRequest, LevelMessageError> {
    if text.len() > MAX_LEVEL_MESSAGE_BYTES {
        return Err(LevelMessageError::TooLong(text.len()));
    }
    let request: LevelRequest =
        serde_json::from_str(text).map_err(|e| LevelMessageError::Json(e.to_string()))?;
    check_level_change(request.level_change)?;
    Ok(request)
}

/// A robot stands at a lift or stairs when this close to its node.
pub(crate) const AT_LEVEL_WAY_M: f64 = 1.5;

/// The lift and stairs edges a robot at `(x, y)` on `level` (map frame) can take: those
/// of the nearest route node within [`AT_LEVEL_WAY_M`]. Edge ids and what they offer
/// (bearings in the map frame).
pub(crate) fn plan_level_ways(
    plan: &FloorPlan,
    x_m: f64,
    y_m: f64,
    level: i64,
) -> Vec<(usize, LevelWay)> {
    let Some(node) = plan.nearest_route_node(x_m, y_m, level) else {
        return Vec::new();
    };
    let n = &plan.nodes[node];
    if (n.x_m - x_m).hypot(n.y_m - y_m) > AT_LEVEL_WAY_M {
        return Vec::new();
    }
    plan.outgoing_walkable(node)
        .into_iter()
        .filter_map(|e| {
            let change = plan.nodes[plan.edge_end(e)].level - n.level;
            if change == 0 {
                return None;
            }
            let lift = plan
                .places
                .iter()
                .any(|p| p.category.as_deref() == Some("lift") && p.access_nodes.contains(&node));
            Some((
                e,
                LevelWay {
                    level_change: change,
                    bearing_deg: plan.edge_bearing_deg(e),
                    kind: if lift { "lift" } else { "stairs" }.into(),
                },
            ))
        })
        .take(MAX_LEVEL_WAYS)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_and_requests_round_trip_and_bad_ones_are_refused() {
        let state = LevelState {
            level: 1,
            ways_here: vec![LevelWay {
                level_change: -1,
                bearing_deg: None,
                kind: "lift".into(),
            }],
            request_id: Some(3),
            phase: Some(RidePhase::Arrived),
            reason: None,
        };
        let text = serde_json::to_string(&state).unwrap();
        assert_eq!(parse_state(&text).unwrap(), state);
        // A bare state from a robot that has no lift interface beyond its level.
        assert_eq!(parse_state(r#"{"level": 0}"#).unwrap().ways_here, vec![]);
        assert!(matches!(
            parse_state(r#"{"level": 0, "ways_here": [{"level_change": 0}]}"#),
            Err(LevelMessageError::LevelChange(0))
        ));
        assert!(matches!(
            parse_state(&" ".repeat(MAX_LEVEL_MESSAGE_BYTES + 1)),
            Err(LevelMessageError::TooLong(_))
        ));
        assert!(parse_state("{").is_err());
        let request = parse_request(r#"{"request_id": 7, "level_change": 1}"#).unwrap();
        assert_eq!(request.level_change, 1);
        assert!(parse_request(r#"{"request_id": 7, "level_change": 99}"#).is_err());
    }

    #[test]
    fn the_campus_lift_lobby_offers_a_ride_up_and_a_corridor_offers_none() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/campus.geojson"))
                .unwrap();
        let plan = crate::floorplan::parse_floor_plan(&text, "campus").unwrap();
        // Lift Lobby A at (-40, 20) on level 0; a robot 1 m from it.
        let ways = plan_level_ways(&plan, -39.0, 20.0, 0);
        assert_eq!(ways.len(), 1, "{ways:?}");
        assert_eq!(ways[0].1.level_change, 1);
        assert_eq!(ways[0].1.kind, "lift");
        // Up there, the same lift goes down.
        let down = plan_level_ways(&plan, -40.0, 20.0, 1);
        assert_eq!(down.len(), 1);
        assert_eq!(down[0].1.level_change, -1);
        // Midway along a corridor: nothing.
        assert!(plan_level_ways(&plan, -20.0, 0.0, 0).is_empty());
    }
}
