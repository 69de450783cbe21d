//! Robot faults injected into the simulated world, each at a time of the mission: a
//! corridor closed (a fire door shut on the way the robot is about to take), a stalled
//! drive (the robot does not move), the sign reader's endpoint down, the camera silent,
//! and an odometry slip. The core is told none of it: it meets them as a robot would, as
//! a blocked way, no progress, unavailable answers, no sightings, a jump in odometry.

use serde::Serialize;

/// Which fault, for the command line and tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum RobotFaultKind {
    /// From the fault's time on, the next corridor the robot sets off along is closed for
    /// good (both ways).
    BlockedCorridor,
    /// The drive does nothing for 20 s: motion commands run and the robot stays put.
    Stall,
    /// For 20 s every motion command is aborted at once (a navigation stack rejecting
    /// goals, a motor controller in its error state); the robot stays put.
    MotionAbort,
    /// The sign reader (a VLM endpoint) answers nothing for 60 s.
    ParserOutage,
    /// The camera publishes nothing for 10 s: no sightings, no reads.
    CameraOutage,
    /// Odometry jumps by 1 m sideways and 20 degrees once (a wheel slipped).
    OdometrySlip,
}

impl RobotFaultKind {
    pub fn name(self) -> &'static str {
        match self {
            RobotFaultKind::BlockedCorridor => "blocked-corridor",
            RobotFaultKind::Stall => "stall",
            RobotFaultKind::MotionAbort => "motion-abort",
            RobotFaultKind::ParserOutage => "parser-outage",
            RobotFaultKind::CameraOutage => "camera-outage",
            RobotFaultKind::OdometrySlip => "odometry-slip",
        }
    }

    /// How long the fault lasts, seconds (0: it happens once).
    pub fn duration_s(self) -> f64 {
        match self {
            RobotFaultKind::Stall | RobotFaultKind::MotionAbort => 20.0,
            RobotFaultKind::ParserOutage => 60.0,
            RobotFaultKind::CameraOutage => 10.0,
            RobotFaultKind::BlockedCorridor | RobotFaultKind::OdometrySlip => 0.0,
        }
    }
}

/// A fault and when it strikes, seconds of simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RobotFault {
    pub kind: RobotFaultKind,
    pub at_s: f64,
}

impl RobotFault {
    /// Whether a lasting fault is on at `t_s`.
    pub fn active(&self, kind: RobotFaultKind, t_s: f64) -> bool {
        self.kind == kind && t_s >= self.at_s && t_s < self.at_s + kind.duration_s()
    }
}

/// What the world did about its fault, so a test can tell it struck.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FaultLog {
    /// Edges closed by `blocked-corridor`.
    pub closed_edges: Vec<usize>,
    /// Motion steps swallowed by `stall`.
    pub stalled_steps: usize,
    /// Motion commands aborted by `motion-abort`.
    pub aborted_motions: usize,
    /// Requests refused by an outage.
    pub refused_requests: usize,
    /// Whether the odometry slip happened.
    pub slipped: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lasting_faults_are_on_for_their_duration_only() {
        let f = RobotFault {
            kind: RobotFaultKind::ParserOutage,
            at_s: 30.0,
        };
        assert!(!f.active(RobotFaultKind::ParserOutage, 29.9));
        assert!(f.active(RobotFaultKind::ParserOutage, 30.0));
        assert!(f.active(RobotFaultKind::ParserOutage, 89.9));
        assert!(!f.active(RobotFaultKind::ParserOutage, 90.0));
        assert!(!f.active(RobotFaultKind::CameraOutage, 40.0));
    }
}
