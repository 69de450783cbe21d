//! The mission report (docs/FORMATS.md section 3).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionEvent {
    pub t_s: f64,
    pub kind: EventKind,
    pub detail: String,
}

/// What happened (the report's `events[].kind`, docs/FORMATS.md section 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    Start,
    SignSeen,
    SignRead,
    ParseFailed,
    GoalCue,
    GoalChosen,
    Belief,
    Localized,
    Blocked,
    Halted,
    Arrived,
    GaveUp,
    Stopped,
    /// A sensor or the sign reader did not answer; the mission waits it out.
    Outage,
    /// A board the floor plan disagrees with where the robot surely is: left out.
    SuspectSign,
    /// A motion was aborted by the robot; it is tried again after a wait.
    MotionRetry,
    /// A door plate bearing on arrival: the goal's read on the way (the robot will look
    /// round), or none found after a look round where the belief is sure.
    Plate,
}

impl EventKind {
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Start => "start",
            EventKind::SignSeen => "sign_seen",
            EventKind::SignRead => "sign_read",
            EventKind::ParseFailed => "parse_failed",
            EventKind::GoalCue => "goal_cue",
            EventKind::GoalChosen => "goal_chosen",
            EventKind::Belief => "belief",
            EventKind::Localized => "localized",
            EventKind::Blocked => "blocked",
            EventKind::Halted => "halted",
            EventKind::Arrived => "arrived",
            EventKind::GaveUp => "gave_up",
            EventKind::Stopped => "stopped",
            EventKind::Outage => "outage",
            EventKind::SuspectSign => "suspect_sign",
            EventKind::MotionRetry => "motion_retry",
            EventKind::Plate => "plate",
        }
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// Why a mission ended (the report's `stop_reason`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Arrival declared and the world agrees the robot is at the goal.
    Arrived,
    /// The tree ended without a true arrival.
    GaveUp,
    /// The time limit was reached.
    Timeout,
    /// The tree looped without consuming time.
    Livelock,
    /// Stopped from outside (SIGINT/SIGTERM): the report is partial.
    Interrupted,
    /// The wall-clock limit (`--max-wall-s`) was reached.
    WallTimeLimit,
    /// The robot declared arrival, and the world's truth puts it elsewhere: a false
    /// arrival, counted apart so that it can never hide among the failures.
    WrongArrival,
}

impl StopReason {
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Arrived => "arrived",
            StopReason::GaveUp => "gave_up",
            StopReason::Timeout => "timeout",
            StopReason::Livelock => "error: the tree looped without consuming time (livelock)",
            StopReason::Interrupted => "interrupted",
            StopReason::WallTimeLimit => "wall_time_limit",
            StopReason::WrongArrival => "wrong_arrival",
        }
    }

    fn parse(s: &str) -> Option<StopReason> {
        [
            StopReason::Arrived,
            StopReason::GaveUp,
            StopReason::Timeout,
            StopReason::Livelock,
            StopReason::Interrupted,
            StopReason::WallTimeLimit,
            StopReason::WrongArrival,
        ]
        .into_iter()
        .find(|r| r.as_str() == s)
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

// The report keeps the strings it always had.
impl Serialize for StopReason {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for StopReason {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<StopReason, D::Error> {
        let s = String::deserialize(d)?;
        StopReason::parse(&s)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown stop_reason {s:?}")))
    }
}

/// How a `goal_cue` event that follows a cue naming the goal itself ends (the others
/// follow a place listed near it).
pub const FOLLOWING_TO_THE_GOAL: &str = "following it to the goal";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    pub map: String,
    pub goal: String,
    pub seed: u64,
    pub strategy: String,
    pub perception: String,
    /// The start's node id; -1 with `start_unknown`.
    pub start_node: i64,
    /// Nobody knew the start (a ROS mission): `shortest_path_m` and `spl` are 0, and
    /// `success` is the robot's own declared arrival (see docs/FORMATS.md).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub start_unknown: bool,
    /// The world gave no truth to judge the arrival by (a robot): `success` is the
    /// robot's own judgement (the goal's plate read, a sure belief at the goal), which
    /// only the robot's truth (sim-robot's `at_goal`) can confirm.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub judged_by_robot: bool,
    pub success: bool,
    pub stop_reason: StopReason,
    pub path_length_m: f64,
    pub shortest_path_m: f64,
    pub spl: f64,
    pub sim_time_s: f64,
    pub ticks: u64,
    pub signs_seen: usize,
    pub signs_read: usize,
    pub parser_calls: usize,
    pub localized_after_signs: Option<usize>,
    /// What first put the belief over the threshold: `junctions` (motion and the
    /// corridors seen), `boards` or `plates`. Signs read before localizing are not
    /// credited with it unless a board's update did it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub localized_by: Option<String>,
    /// Whether the hypothesis that first passed the threshold was right (ground truth).
    pub localized_correctly: Option<bool>,
    /// The belief's top hypothesis after each update (strategy `signs`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub belief: Vec<BeliefSample>,
    pub halted_actions: usize,
    /// Seconds spent waiting out outages (the sign reader or the camera not answering).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub outage_wait_s: f64,
    /// Boards (tracker ids) whose reading the floor plan disagreed with where the belief
    /// was sure of the pose: left out of the belief.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub suspect_signs: Vec<i64>,
    pub events: Vec<MissionEvent>,
    /// Ground-truth trajectory `[x, y, level]`, one point per second, for rendering.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trajectory: Vec<[f64; 3]>,
    /// Calls, tokens and latency of the VLM parser (perception `vlm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vlm: Option<VlmUsage>,
    /// What the rendered camera did (perception `rendered`): frames, trigger firings,
    /// boards detected, plane fits, crops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rendered: Option<RenderedStats>,
    /// What the ROS 2 bridge did (`signnav ros mission`): frames, boards tracked, goals
    /// sent, succeeded and cancelled, twists, signs published. Free-form JSON because the
    /// bridge is an optional feature the core does not link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros: Option<serde_json::Value>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The floor-plan belief at one moment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefSample {
    pub t_s: f64,
    pub signs_read: usize,
    pub top_node: i64,
    pub yaw_deg: f64,
    pub probability: f64,
    /// Against ground truth (within 3 m and 45 degrees), where the world knows it.
    pub correct: Option<bool>,
}

/// Success weighted by path length.
pub fn spl(success: bool, shortest_m: f64, path_m: f64) -> f64 {
    if !success || !shortest_m.is_finite() {
        return 0.0;
    }
    if shortest_m <= 0.0 {
        return 1.0;
    }
    shortest_m / path_m.max(shortest_m)
}

/// Rounds for reports: stable text, no float noise in golden files.
pub fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// What the VLM cost over a run, for mission reports (counted by `perception::vlm`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VlmUsage {
    pub api: String,
    pub model: String,
    /// Signs asked for, and how many of those the cache answered.
    pub signs: usize,
    pub cache_hits: usize,
    /// Requests (samples) sent, HTTP attempts including retries, requests that failed.
    pub requests: usize,
    pub attempts: usize,
    pub failed_requests: usize,
    /// Signs refused at once because the circuit breaker was open.
    pub circuit_open_skips: usize,
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    pub latency_ms_median: Option<f64>,
    pub latency_ms_p95: Option<f64>,
    pub latency_ms_max: Option<f64>,
    /// How a `vlm-replay` server found its answers (by the sign `key` the client sent, by
    /// `image-hash`, or by reading the `image-content`), when it says.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub answered_by: std::collections::BTreeMap<String, usize>,
}

/// What the rendered camera did over a run (counted by `sim::rendered`), for the report and
/// for people wondering what the camera did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RenderedStats {
    pub frames: usize,
    pub fired: usize,
    pub boards_detected: usize,
    /// Boards whose plane came out as floor or ceiling, dropped.
    #[serde(default)]
    pub boards_not_upright: usize,
    /// Boards the tracker started a track for (a board seen again keeps its track).
    #[serde(default)]
    pub board_tracks: usize,
    /// Reads of a board that is a floor-plan sign: the parser was handed that sign (a
    /// `vlm` parser then sends its replay key with the crop).
    #[serde(default)]
    pub reads_of_matched_signs: usize,
    /// Reads of a board that matches no floor-plan sign (a false detection, or a sign the
    /// plan lacks): only the pixels go to the parser.
    #[serde(default)]
    pub reads_of_unmatched_boards: usize,
    pub plane_fits_failed: usize,
    pub crops: usize,
    pub trigger_ms_median: Option<f64>,
    /// Door plates seen in the frames (small one-line panels, never tracked as boards),
    /// panels taken for a plate seen there before, and plate readings that named one.
    #[serde(default)]
    pub plates_seen: usize,
    #[serde(default)]
    pub plates_seen_again: usize,
    #[serde(default)]
    pub plate_readings: usize,
}

impl MissionReport {
    /// Whether the robot read a cue naming its goal (a `goal_cue` event following it to
    /// the goal): a search that never did was never shown the way.
    pub fn read_a_cue_naming_the_goal(&self) -> bool {
        self.events
            .iter()
            .any(|e| e.kind == EventKind::GoalCue && e.detail.ends_with(FOLLOWING_TO_THE_GOAL))
    }
}
