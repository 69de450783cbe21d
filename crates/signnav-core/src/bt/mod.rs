//! The behaviour tree: the action vocabulary, trees as data (`trees/*.json`), their
//! validation, the runner that halts abandoned actions (bonsai-bt does not), tick logs
//! and Graphviz export.

mod runner;
mod tree_file;

pub use bonsai_bt::{Behavior, Status};
pub use runner::{ActionExecutor, TickLogEntry, TreeRunner, MAX_ACTION_CALLS_PER_TICK};
pub use tree_file::{
    default_tree, load_tree_file, parse_tree, to_dot, validate_tree, TreeError, DEFAULT_TREE_JSON,
};

use serde::{Deserialize, Serialize};

/// Everything a tree can ask the robot to check or do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Action {
    /// Condition: Success when the robot reads the goal's plate where it stands.
    AtGoal,
    /// Running until the robot is at the goal, then Success: the loop guard of a mission.
    WaitUntilAtGoal,
    /// Condition: Success when the sign trigger fires on a sign not yet read (and makes it
    /// the target sign).
    SignTriggered,
    /// Running while the trigger stays quiet, Success as soon as it fires: pre-empts the
    /// motion it guards.
    WatchForSigns,
    /// Confirms the target sign in the current frame and estimates its plane.
    DetectSign,
    /// Drives to the canonical viewpoint of the target sign (motion).
    ServoToSign,
    /// Reads the target sign with the perception model.
    ParseSign,
    /// Puts the reading into the map: cues become world bearings from the sign.
    UpdateMap,
    /// Chooses where to go next: a cue naming the goal, else the way we were going, else
    /// the least-visited way.
    ChooseGoal,
    /// Follows the chosen way until the next route node (motion).
    FollowGoal,
    /// Stops and declares arrival; Failure unless at the goal.
    DeclareArrival,
}

impl Action {
    pub const ALL: [Action; 11] = [
        Action::AtGoal,
        Action::WaitUntilAtGoal,
        Action::SignTriggered,
        Action::WatchForSigns,
        Action::DetectSign,
        Action::ServoToSign,
        Action::ParseSign,
        Action::UpdateMap,
        Action::ChooseGoal,
        Action::FollowGoal,
        Action::DeclareArrival,
    ];

    /// Actions that command motion and must be cancelled when abandoned.
    pub fn is_motion(self) -> bool {
        matches!(self, Action::ServoToSign | Action::FollowGoal)
    }

    pub fn name(self) -> &'static str {
        match self {
            Action::AtGoal => "AtGoal",
            Action::WaitUntilAtGoal => "WaitUntilAtGoal",
            Action::SignTriggered => "SignTriggered",
            Action::WatchForSigns => "WatchForSigns",
            Action::DetectSign => "DetectSign",
            Action::ServoToSign => "ServoToSign",
            Action::ParseSign => "ParseSign",
            Action::UpdateMap => "UpdateMap",
            Action::ChooseGoal => "ChooseGoal",
            Action::FollowGoal => "FollowGoal",
            Action::DeclareArrival => "DeclareArrival",
        }
    }
}
