//! Off the corridors by Twist: servo detours to a reading viewpoint and the way back to
//! where the detour left, one step of Twist towards an odometry-frame pose, and the
//! deadline and stall watch every motion shares.

use super::{ActiveMotion, RejoinPoint, Whereabouts, STALL_S};
use crate::geometry::{wrap_rad, Pose2};
use crate::ros::robot_world::RosWorld;
use crate::world::{MotionCommand, MotionStatus};
use std::time::Instant;

impl RosWorld {
    /// A servo detour: off the corridors to an odometry-frame pose (the viewpoint).
    pub(super) fn servo_to(
        &mut self,
        command: &MotionCommand,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
    ) -> MotionStatus {
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            let here = self.odometry.map_or([0.0, 0.0], |p| [p.x_m, p.y_m]);
            let back_to = match &self.whereabouts {
                Whereabouts::Junction { at_m, .. } => RejoinPoint::Junction { at_m: *at_m },
                Whereabouts::Corridor { handle, follow } => {
                    let (along, _) = follow.line_coordinates(here[0], here[1]);
                    RejoinPoint::Corridor {
                        handle: *handle,
                        follow: follow.clone(),
                        at_m: follow.point(along.max(0.0), 0.0),
                    }
                }
                Whereabouts::OffRoute { back_to } => back_to.clone(),
            };
            self.whereabouts = Whereabouts::OffRoute { back_to };
            let distance = self.odometry.map_or(0.0, |p| p.distance_to(x_m, y_m));
            tracing::debug!(
                "servo to ({x_m:.2}, {y_m:.2}) heading {:.0} deg (odometry frame), {distance:.1} m \
                 from {:?}",
                heading_rad.to_degrees(),
                self.odometry
            );
            let limit_s = distance / self.settings.servo_speed_mps.max(0.05) * 3.0 + 20.0;
            self.active = Some(ActiveMotion::new(command, limit_s));
        }
        self.twist_towards(
            [x_m, y_m, heading_rad],
            "the servo move did not reach its viewpoint in time",
        )
    }

    /// Back from a detour to where it left the junction or corridor (facing along the
    /// corridor); already there when the robot is on its corridors.
    pub(super) fn rejoin(&mut self, command: &MotionCommand) -> MotionStatus {
        let Whereabouts::OffRoute { back_to } = &self.whereabouts else {
            return MotionStatus::Done { used_s: 0.0 };
        };
        let back_to = back_to.clone();
        let at_m = match &back_to {
            RejoinPoint::Junction { at_m } | RejoinPoint::Corridor { at_m, .. } => *at_m,
        };
        let pose = self.odometry;
        let heading = match (&back_to, pose) {
            (RejoinPoint::Corridor { follow, .. }, _) => follow.bearing_deg.to_radians(),
            (_, Some(p)) if p.distance_to(at_m[0], at_m[1]) > 0.05 => {
                (at_m[1] - p.y_m).atan2(at_m[0] - p.x_m)
            }
            (_, Some(p)) => p.heading_rad,
            _ => 0.0,
        };
        let target = [at_m[0], at_m[1], wrap_rad(heading)];
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            self.publish_goal(target);
            let distance = pose.map_or(0.0, |p| p.distance_to(at_m[0], at_m[1]));
            let limit_s = distance / self.settings.servo_speed_mps.max(0.05) * 3.0 + 20.0;
            self.active = Some(ActiveMotion::new(command, limit_s));
        }
        let status =
            self.twist_towards(target, "the robot did not get back from its detour in time");
        if let MotionStatus::Done { .. } = status {
            self.whereabouts = match back_to {
                RejoinPoint::Junction { at_m } => Whereabouts::Junction { at_m, shown: None },
                RejoinPoint::Corridor { handle, follow, .. } => {
                    Whereabouts::Corridor { handle, follow }
                }
            };
        }
        status
    }

    /// When the active motion has stalled or run past its deadline: stops the robot and
    /// says why. A stall is `Aborted` (it may work when tried again: the core retries); a
    /// motion that kept moving yet never got there is `Blocked`.
    pub(super) fn past_deadline(&mut self, too_late: &str) -> Option<MotionStatus> {
        let now = Instant::now();
        let odometry = self.odometry;
        let active = self.active.as_mut()?;
        if active.stalled(odometry, now) {
            self.stats.motions_stalled += 1;
            self.stop();
            return Some(MotionStatus::Aborted {
                reason: format!("the robot did not move for {STALL_S:.0} s while driven"),
            });
        }
        if now < active.deadline {
            return None;
        }
        self.stop();
        Some(MotionStatus::Blocked {
            reason: too_late.to_string(),
        })
    }

    /// Sends a twist for the active motion (a non-zero one arms the stall watch).
    pub(super) fn drive_twist(&mut self, linear_mps: f64, angular_radps: f64) {
        if let Some(active) = self.active.as_mut() {
            if linear_mps.abs() > 1e-3 || angular_radps.abs() > 1e-3 {
                active.commanded = true;
            }
        }
        self.send_twist(linear_mps, angular_radps);
    }

    /// One step of Twist towards `[x, y, heading]` (odometry frame) for the active motion.
    pub(super) fn twist_towards(&mut self, target: [f64; 3], too_late: &str) -> MotionStatus {
        if let Some(late) = self.past_deadline(too_late) {
            return late;
        }
        let Some(pose) = self.odometry else {
            return MotionStatus::Running;
        };
        let [x_m, y_m, heading_rad] = target;
        let (linear, angular, done) =
            servo_twist(&pose, x_m, y_m, heading_rad, self.settings.servo_speed_mps);
        if done {
            self.send_twist(0.0, 0.0);
            self.active = None;
            MotionStatus::Done { used_s: 0.0 }
        } else {
            self.drive_twist(linear, angular);
            MotionStatus::Running
        }
    }
}

/// Linear and angular speed towards an odometry-frame pose, and whether it is reached
/// (within 8 cm and 3 degrees). Turns on the spot while the target is well off the
/// heading, slows down near it (the odometry lags a frame behind).
pub fn servo_twist(
    pose: &Pose2,
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
    max_speed_mps: f64,
) -> (f64, f64, bool) {
    const TURN_GAIN: f64 = 1.5;
    const MAX_TURN_RADPS: f64 = 0.8;
    let (dx, dy) = (x_m - pose.x_m, y_m - pose.y_m);
    let distance = dx.hypot(dy);
    if distance > 0.08 {
        let error = wrap_rad(dy.atan2(dx) - pose.heading_rad);
        let angular = (TURN_GAIN * error).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS);
        let linear = if error.abs() > 0.35 {
            0.0
        } else {
            (0.8 * distance).min(max_speed_mps)
        };
        return (linear, angular, false);
    }
    let error = wrap_rad(heading_rad - pose.heading_rad);
    if error.abs() > 3f64.to_radians() {
        (
            0.0,
            (TURN_GAIN * error).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS),
            false,
        )
    } else {
        (0.0, 0.0, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, yaw_deg: f64) -> Pose2 {
        Pose2 {
            x_m: x,
            y_m: y,
            heading_rad: yaw_deg.to_radians(),
            level: 0,
        }
    }

    #[test]
    fn the_servo_turns_first_then_drives_then_turns_to_the_heading() {
        let (v, w, done) = servo_twist(&pose(0.0, 0.0, 0.0), 0.0, 2.0, 0.0, 0.5);
        assert!(
            !done && v == 0.0 && w > 0.0,
            "target to the left: turn left on the spot"
        );
        let (v, w, done) = servo_twist(&pose(0.0, 0.0, 90.0), 0.0, 2.0, 0.0, 0.5);
        assert!(!done && (v - 0.5).abs() < 1e-9 && w.abs() < 1e-9);
        let (v, w, done) = servo_twist(&pose(0.0, 1.99, 90.0), 0.0, 2.0, 0.0, 0.5);
        assert!(
            !done && v == 0.0 && w < 0.0,
            "there: turn right to face east"
        );
        let (_, _, done) = servo_twist(&pose(0.0, 1.99, 1.0), 0.0, 2.0, 0.0, 0.5);
        assert!(done);
    }

    /// Simulates the controller against a unicycle whose odometry lags a step behind.
    #[test]
    fn the_servo_converges_with_lagging_odometry() {
        let mut truth = pose(0.0, 0.0, 0.0);
        let mut seen = truth;
        let mut steps = 0;
        loop {
            let (v, w, done) = servo_twist(&seen, 2.0, -1.0, 120f64.to_radians(), 0.5);
            if done {
                break;
            }
            seen = truth;
            truth.heading_rad = wrap_rad(truth.heading_rad + w * 0.1);
            truth.x_m += v * 0.1 * truth.heading_rad.cos();
            truth.y_m += v * 0.1 * truth.heading_rad.sin();
            steps += 1;
            assert!(steps < 600, "no convergence: {truth:?}");
        }
        assert!(truth.distance_to(2.0, -1.0) < 0.15, "{truth:?}");
    }
}
