//! Driving the robot: one motion command at a time, what its answer means for the
//! junction memory and the plan (done, blocked, aborted and retried with a doubling wait).

use super::report::EventKind;
use super::Mission;
use crate::bt::{Action, Status};
use crate::world::{Location, MotionCommand, MotionStatus, World, WorldRequest, WorldResponse};

/// An aborted motion waiting to be tried again: the command, how many times it was
/// aborted, and when to try next.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct MotionRetry {
    command: MotionCommand,
    aborts: u32,
    next_try_s: f64,
}

/// An aborted motion is tried again this many times (after 2, 4, 8, 16 s) before its way
/// counts as blocked.
const MAX_MOTION_RETRIES: u32 = 4;
const MOTION_RETRY_FIRST_WAIT_S: f64 = 2.0;

impl<W: World> Mission<W> {
    /// Drives `command` for `action`. A different command is never sent while one is
    /// active: the old one is cancelled first, so the world runs at most one at a time.
    pub(super) fn drive(
        &mut self,
        action: Action,
        command: MotionCommand,
        dt_s: f64,
    ) -> (Status, f64) {
        if self
            .active_motion
            .as_ref()
            .is_some_and(|(_, active)| *active != command)
        {
            self.call(WorldRequest::Stop);
        }
        self.active_motion = Some((action, command.clone()));
        // Driving moves the robot away from any plate it read (turning on the spot does not).
        if !matches!(command, MotionCommand::Turn { .. }) {
            self.arrival.arrived_here = false;
        }
        // An aborted motion is tried again only when its wait is over.
        if self
            .motion_retry
            .as_ref()
            .is_some_and(|r| r.command != command)
        {
            self.motion_retry = None;
        }
        if self
            .motion_retry
            .as_ref()
            .is_some_and(|r| self.t_s < r.next_try_s)
        {
            return (Status::Running, 0.0);
        }
        let status = match self.call(WorldRequest::Drive {
            command: command.clone(),
            dt_s,
        }) {
            WorldResponse::Motion {
                status: MotionStatus::Aborted { reason },
            } => match self.motion_aborted(&command, reason) {
                Some(blocked) => WorldResponse::Motion {
                    status: MotionStatus::Blocked { reason: blocked },
                },
                None => return (Status::Running, 0.0),
            },
            other => other,
        };
        if let WorldResponse::Motion {
            status: MotionStatus::Running | MotionStatus::Done { .. },
        } = status
        {
            self.motion_retry = None;
        }
        match status {
            WorldResponse::Motion {
                status: MotionStatus::Running,
            } => (Status::Running, 0.0),
            WorldResponse::Motion {
                status: MotionStatus::Done { used_s },
            } => {
                self.active_motion = None;
                self.motion_done(&command);
                (Status::Success, (dt_s - used_s).max(0.0))
            }
            WorldResponse::Motion {
                status: MotionStatus::Blocked { reason },
            } => {
                self.motion_retry = None;
                self.active_motion = None;
                if let MotionCommand::TakeOpening { opening, .. } = command {
                    if let Some((junction, way)) = self.leaving.take() {
                        self.junctions.mark_blocked(junction, way);
                    }
                    self.close_plan_edge_of(opening);
                }
                self.planned = None;
                self.event(EventKind::Blocked, reason);
                (Status::Failure, dt_s)
            }
            other => {
                self.active_motion = None;
                self.planned = None;
                self.failure = Some(format!("world did not answer a motion command: {other:?}"));
                (Status::Failure, dt_s)
            }
        }
    }

    /// An aborted motion: schedules another try after a doubling wait, or, once it was
    /// aborted more than [`MAX_MOTION_RETRIES`] times, gives the reason to treat it as
    /// blocked.
    fn motion_aborted(&mut self, command: &MotionCommand, reason: String) -> Option<String> {
        let aborts = self.motion_retry.as_ref().map_or(0, |r| r.aborts) + 1;
        if aborts > MAX_MOTION_RETRIES {
            self.motion_retry = None;
            return Some(format!(
                "{reason}; aborted {aborts} times, giving this way up"
            ));
        }
        let wait_s = MOTION_RETRY_FIRST_WAIT_S * f64::from(1u32 << (aborts - 1));
        self.event(
            EventKind::MotionRetry,
            format!(
                "{reason}; trying again in {wait_s:.0} s (retry {aborts} of {MAX_MOTION_RETRIES})"
            ),
        );
        self.motion_retry = Some(MotionRetry {
            command: command.clone(),
            aborts,
            next_try_s: self.t_s + wait_s,
        });
        None
    }

    fn motion_done(&mut self, command: &MotionCommand) {
        match *command {
            MotionCommand::TakeOpening { .. } => {
                let left = self.leaving.take();
                if let Some((junction, way)) = left {
                    self.junctions.mark_unblocked(junction, way);
                }
                self.planned = None;
                self.arrive_at_junction(true, left);
            }
            MotionCommand::RejoinNearest => {
                self.planned = None;
                // The corridor left for the detour is not known to lead anywhere.
                self.leaving = None;
                self.arrive_at_junction(true, None);
                if let Some(j) = self.junction {
                    self.anchor_guidance(j);
                }
            }
            MotionCommand::Turn { .. } => {
                self.planned = None;
                self.arrival.turns_done += 1;
            }
            // At the viewpoint the robot is off its route until it rejoins: no arrival
            // (which needs it standing at a junction) is judged from here.
            MotionCommand::DriveToPose { .. } => self.location = Location::OffRoute,
        }
    }
}
