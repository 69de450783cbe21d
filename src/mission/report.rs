//! The mission report (FORMATS.md section 3).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionEvent {
    pub t_s: f64,
    pub kind: String,
    pub detail: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    pub map: String,
    pub goal: String,
    pub seed: u64,
    pub strategy: String,
    pub perception: String,
    pub start_node: i64,
    pub success: bool,
    pub stop_reason: String,
    pub path_length_m: f64,
    pub shortest_path_m: f64,
    pub spl: f64,
    pub sim_time_s: f64,
    pub ticks: u64,
    pub signs_seen: usize,
    pub signs_read: usize,
    pub parser_calls: usize,
    pub localized_after_signs: Option<usize>,
    /// Whether the hypothesis that first passed the threshold was right (ground truth).
    pub localized_correctly: Option<bool>,
    /// The belief's top hypothesis after each update (strategy `signs`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub belief: Vec<BeliefSample>,
    pub halted_actions: usize,
    pub events: Vec<MissionEvent>,
    /// Ground-truth trajectory `[x, y, level]`, one point per second, for rendering.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trajectory: Vec<[f64; 3]>,
    /// Calls, tokens and latency of the VLM parser (perception `vlm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vlm: Option<crate::perception::vlm::VlmUsage>,
    /// What the rendered camera did (perception `rendered`): frames, trigger firings,
    /// boards detected, plane fits, crops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rendered: Option<crate::sim::rendered::RenderedStats>,
    /// What the ROS 2 bridge did (`signnav ros mission`): frames, boards tracked, goals
    /// sent, succeeded and cancelled, twists, signs published. Free-form JSON because the
    /// bridge is an optional feature the core does not link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros: Option<serde_json::Value>,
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
