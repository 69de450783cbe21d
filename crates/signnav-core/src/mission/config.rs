//! What a mission is asked to do and within which bounds: the strategy, the configuration
//! every entry point fills in (flags, a recording's header, a benchmark) and the one check
//! of its numbers, and the errors a mission refuses to start with.

use crate::camera::CameraIntrinsics;
use crate::servo::ServoOptions;
use serde::{Deserialize, Serialize};

/// How the robot decides where to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Read signs and follow the cues that name the goal; explore where none does.
    Signs,
    /// Read signs but use no floor plan: follow cues naming the goal, else explore.
    Mapless,
    /// Never read signs: explore the least-visited ways (the baseline).
    Explore,
    /// Know the start and the floor plan: walk the shortest path (the upper bound).
    Oracle,
}

impl Strategy {
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Signs => "signs",
            Strategy::Mapless => "mapless",
            Strategy::Explore => "explore",
            Strategy::Oracle => "oracle",
        }
    }
}

#[derive(Clone, Debug)]
pub struct MissionConfig {
    pub goal: String,
    /// The start, for scoring (shortest path, SPL) and for the `oracle` strategy, which is
    /// told it; the other strategies never see it.
    pub start_node: usize,
    /// False where nobody knows the start (a robot over ROS 2): the report then has no
    /// shortest path or SPL, and success is the robot's own declared arrival (the goal's
    /// plate read), since its world has no floor-plan truth to confirm it.
    pub start_known: bool,
    /// Yaw of the odometry frame in the floor plan's, degrees: told to `oracle` only.
    pub start_yaw_deg: f64,
    pub seed: u64,
    pub strategy: Strategy,
    pub perception: String,
    pub max_time_s: f64,
    pub dt_s: f64,
    pub success_radius_m: f64,
    pub intrinsics: CameraIntrinsics,
    pub servo: ServoOptions,
    /// Reads of one sign that may fail before it is ignored.
    pub max_parse_attempts: u32,
    /// An edge walked this many times means the robot is going round in circles.
    pub max_edge_visits: u32,
    /// The trigger fires on boards at most this far away.
    pub trigger_range_m: f64,
    /// `signs` passes boards by once its belief holds one pose with at least this
    /// probability: a robot that knows where it is on the floor plan gains little from a
    /// servo detour to read another board (the plan already leads), and each detour costs
    /// path length. Below it, and whenever the belief loses confidence again (a plate or
    /// the openings disagree), every board is read. Above 1: read every board.
    pub skip_boards_when_sure: f64,
    pub record: bool,
    pub tick_log: bool,
    /// Stop after this much wall-clock time, seconds (`None`: no limit). Simulated time
    /// is bounded by `max_time_s`; this bounds what a slow parser or world can cost.
    pub max_wall_s: Option<f64>,
    /// Keep the belief over the floor plan after every update, for a picture of how it
    /// narrowed (`mission --render-belief`); off by default (it costs a pass over the
    /// belief per junction).
    pub keep_belief_snapshots: bool,
}

impl MissionConfig {
    /// Simulated seconds a mission gets unless told otherwise (`mission --max-time-s`).
    pub const DEFAULT_MAX_TIME_S: f64 = 900.0;

    pub fn new(goal: &str, start_node: usize) -> MissionConfig {
        MissionConfig {
            goal: goal.to_string(),
            start_node,
            start_known: true,
            start_yaw_deg: 0.0,
            seed: 0,
            strategy: Strategy::Signs,
            perception: "noisy".into(),
            max_time_s: Self::DEFAULT_MAX_TIME_S,
            dt_s: 0.1,
            success_radius_m: 1.0,
            intrinsics: CameraIntrinsics::default(),
            servo: ServoOptions::default(),
            max_parse_attempts: 2,
            max_edge_visits: 4,
            trigger_range_m: 12.0,
            skip_boards_when_sure: DEFAULT_SKIP_BOARDS_WHEN_SURE,
            record: false,
            tick_log: false,
            max_wall_s: None,
            keep_belief_snapshots: false,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("unknown goal {goal:?}: no place of floor plan {map:?} matches it{}; `signnav map places FILE` lists them", if suggestions.is_empty() { String::new() } else { format!(" (closest: {})", suggestions.join(", ")) })]
    UnknownGoal {
        goal: String,
        map: String,
        suggestions: Vec<String>,
    },
    #[error("goal {goal:?} has no walkable route node in the floor plan")]
    UnreachableGoal { goal: String },
    #[error("start node index {0} is not a route node")]
    BadStart(usize),
    #[error("goal {goal:?} is ambiguous: it matches {} equally well; name one of them", candidates.join(", "))]
    AmbiguousGoal {
        goal: String,
        candidates: Vec<String>,
    },
    #[error("the start (node id {start_id}) is already at goal {goal:?}: there is nothing to do")]
    StartAtGoal { goal: String, start_id: i64 },
    #[error("goal {goal:?} cannot be reached from the start (node id {start_id}), or the way there has no finite length")]
    UnreachableFromStart { goal: String, start_id: i64 },
    #[error("{0}")]
    BadConfig(String),
}

/// See [`MissionConfig::skip_boards_when_sure`].
pub const DEFAULT_SKIP_BOARDS_WHEN_SURE: f64 = 0.8;
/// A `skip_boards_when_sure` no probability reaches: every board is read
/// (`--read-every-board`, and recordings made before boards were passed by).
pub const READ_EVERY_BOARD: f64 = 2.0;

/// At most this many ticks in one mission (at 10 Hz, about 115 days).
pub const MAX_TICKS: f64 = 1e8;

impl MissionConfig {
    /// Checks every number of the configuration, wherever it came from (flags, a
    /// recording's header, a benchmark): one check for every entry point.
    pub fn validate(&self) -> Result<(), MissionError> {
        let bad = |what: &str, v: f64, rule: &str| {
            Err(MissionError::BadConfig(format!(
                "{what} must be {rule}, got {v}"
            )))
        };
        if !(self.dt_s.is_finite() && self.dt_s >= 0.001 && self.dt_s <= 1.0) {
            return bad("the tick length dt_s", self.dt_s, "from 0.001 to 1 s");
        }
        if !(self.max_time_s.is_finite() && self.max_time_s > 0.0) {
            return bad(
                "the time limit max_time_s",
                self.max_time_s,
                "a positive number of seconds",
            );
        }
        if self.max_time_s / self.dt_s > MAX_TICKS {
            return bad(
                "the time limit max_time_s",
                self.max_time_s,
                &format!("at most {MAX_TICKS} ticks of dt_s"),
            );
        }
        if !(self.success_radius_m.is_finite() && self.success_radius_m > 0.0) {
            return bad(
                "the success radius",
                self.success_radius_m,
                "a positive number of metres",
            );
        }
        if !(self.trigger_range_m.is_finite() && self.trigger_range_m > 0.0) {
            return bad(
                "the trigger range",
                self.trigger_range_m,
                "a positive number of metres",
            );
        }
        if !(self.skip_boards_when_sure.is_finite() && self.skip_boards_when_sure > 0.0) {
            return bad(
                "the confidence to pass boards by",
                self.skip_boards_when_sure,
                "a positive number (above 1: read every board)",
            );
        }
        if let Some(w) = self.max_wall_s {
            crate::limits::seconds("the wall-clock limit max_wall_s", w, 0.001, 31_536_000.0)
                .map_err(|e| MissionError::BadConfig(e.to_string()))?;
        }
        if !self.start_yaw_deg.is_finite() {
            return bad("the start yaw", self.start_yaw_deg, "finite");
        }
        Ok(())
    }
}
