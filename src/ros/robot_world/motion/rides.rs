//! Lift and stairs rides over the level interface (docs/FORMATS.md section 6): the level
//! changes the robot says it can make where it stands, and a ride asked once and waited
//! for until the robot says it arrived, refused, or the ride ran past its limit.

use super::{ActiveMotion, Whereabouts};
use crate::ros::robot_world::RosWorld;
use crate::world::{MotionCommand, MotionStatus};
use std::time::{Duration, Instant};

/// A level state is taken as where the robot stands when it came after the robot stopped
/// there; a junction waits this long for one (at once when the robot never sent any).
const LEVEL_STATE_WAIT: Duration = Duration::from_millis(1500);
/// A ride (lift or stairs) that has not ended after this long is given up.
const RIDE_LIMIT_S: f64 = 180.0;

impl RosWorld {
    /// The lifts and stairs the robot says it can take from where it stands: from a level
    /// state that came after it stopped here (waiting up to [`LEVEL_STATE_WAIT`] when the
    /// robot speaks the level interface at all).
    pub(super) fn level_ways_here(&mut self) -> Vec<crate::ros::levels::LevelWay> {
        if self.level_state.is_none() {
            return Vec::new();
        }
        let asked = Instant::now();
        loop {
            self.drain_inputs();
            if let Some((state, heard)) = &self.level_state {
                if *heard >= asked {
                    return state.ways_here.clone();
                }
            }
            if asked.elapsed() > LEVEL_STATE_WAIT {
                return Vec::new();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// A lift or stairs ride: asks the robot once, then waits for it to say it arrived.
    pub(super) fn ride(&mut self, command: &MotionCommand, level_change: i64) -> MotionStatus {
        use crate::ros::levels::{LevelRequest, RidePhase};
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            let request_id = self.next_level_request;
            self.next_level_request += 1;
            let request = LevelRequest {
                request_id,
                level_change,
            };
            let Ok(text) = serde_json::to_string(&request) else {
                return MotionStatus::Blocked {
                    reason: "the level request could not be written".into(),
                };
            };
            if let Err(e) = self.level_request_out.publish(text) {
                return MotionStatus::Aborted {
                    reason: format!("the level request was not sent: {e:?}"),
                };
            }
            self.stats.level_rides_asked += 1;
            tracing::debug!("asked the robot to change level by {level_change:+} ({request_id})");
            let mut active = ActiveMotion::new(command, RIDE_LIMIT_S);
            active.ride_request = Some(request_id);
            self.active = Some(active);
        }
        let Some(request_id) = self.active.as_ref().and_then(|a| a.ride_request) else {
            return MotionStatus::Blocked {
                reason: "no level request under way".into(),
            };
        };
        let answer = self
            .level_state
            .as_ref()
            .filter(|(state, _)| state.request_id == Some(request_id))
            .map(|(state, _)| (state.phase, state.reason.clone()));
        match answer {
            Some((Some(RidePhase::Arrived), _)) => {
                self.active = None;
                self.levels_changed += level_change;
                self.stats.level_rides_made += 1;
                let at_m = self.odometry.map_or([0.0, 0.0], |p| [p.x_m, p.y_m]);
                self.whereabouts = Whereabouts::Junction { at_m, shown: None };
                MotionStatus::Done { used_s: 0.0 }
            }
            Some((Some(RidePhase::Refused), reason)) => {
                self.active = None;
                self.stats.level_rides_refused += 1;
                MotionStatus::Blocked {
                    reason: format!(
                        "the robot refused the level change: {}",
                        reason.unwrap_or_else(|| "no reason given".into())
                    ),
                }
            }
            _ => self
                .past_deadline("the lift or stairs ride did not end in time")
                .unwrap_or(MotionStatus::Running),
        }
    }
}
