//! Where the robot is by its own sensors, the openings it sees, and how motion commands
//! become robot commands: corridors followed by laser, servo detours and the way back
//! from them, all as `geometry_msgs/Twist` on the odometry.
//!
//! Why Twist and not NavigateToPose: a corridor is followed by re-planning from every
//! scan, and a detour's way back is short; as goals, short NavigateToPose goals cancelled
//! and re-sent back to back lost their results (3 of 10 in a hospital run over DDS, each
//! a 60 s stall). On a Nav2 robot, route `/cmd_vel` through Nav2's `collision_monitor`
//! so that its safety zones still apply.
//!
//! Corridor following and the junctions it ends at live here; servo detours and Twist
//! towards a pose in [`servo`], lift and stairs rides in [`rides`]; all share the one
//! motion state a robot can be in ([`Whereabouts`], [`ActiveMotion`]).

mod rides;
mod servo;

pub use servo::servo_twist;

use super::inputs::scan_view;
use super::RosWorld;
use crate::geometry::{wrap_deg, wrap_rad, Pose2};
use crate::perception::corridor_follow::{CorridorFollow, FollowStep, JunctionCue};
use crate::world::{Location, MotionCommand, MotionStatus, Opening};
use std::time::{Duration, Instant};

/// A way out seen at the junction, with its handle.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ShownWay {
    handle: u64,
    /// Odometry frame; `None` for a lift the robot stands at.
    bearing_deg: Option<f64>,
    width_m: f64,
    /// Non-zero for a lift or stairs (from the robot's level state).
    level_change: i64,
}

/// Where a servo detour goes back to.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum RejoinPoint {
    Junction {
        at_m: [f64; 2],
    },
    /// The corridor being followed, at the point of its line the detour left.
    Corridor {
        handle: u64,
        follow: CorridorFollow,
        at_m: [f64; 2],
    },
}

/// Where the robot is, as its own motion and sensors tell it.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Whereabouts {
    /// Stopped at a junction found by laser (or where it started); its ways are read
    /// from a scan on the first look and keep their handles until it moves on.
    Junction {
        at_m: [f64; 2],
        shown: Option<Vec<ShownWay>>,
    },
    Corridor {
        handle: u64,
        follow: CorridorFollow,
    },
    OffRoute {
        back_to: RejoinPoint,
    },
}

/// A wall across the corridor this much short of where the core expects the next junction
/// is a closed door, not the junction...
const CLOSED_SHORT_OF_EXPECTED_M: f64 = 3.0;
/// ...and so is one this soon after leaving a junction when nothing is expected (a shut
/// fire door at the corridor's mouth; a dead end this short is a recess).
const CLOSED_SOON_M: f64 = 4.0;

/// A turn on the spot that has not ended after this long is given up (a half turn at
/// the servo's 0.8 rad/s takes 4 s).
const TURN_LIMIT_S: f64 = 20.0;

/// Why a corridor that ended at `along_m` (by `cue`) was closed rather than at a junction,
/// if it was: a wall standing `square` across it (`CorridorFollow::wall_square_across`)
/// well before the junction the core expects, or right after setting off. A wall met
/// askew is a junction as before (a robot that left its junction off the corridor's line).
pub(super) fn closed_corridor(
    cue: JunctionCue,
    along_m: f64,
    expect_m: Option<f64>,
    square: bool,
) -> Option<String> {
    if cue != JunctionCue::WallAhead || !square {
        return None;
    }
    match expect_m {
        Some(e) if along_m + CLOSED_SHORT_OF_EXPECTED_M < e => Some(format!(
            "the corridor is closed: a wall across it {along_m:.1} m along, the next junction \
             expected at {e:.1} m"
        )),
        None if along_m < CLOSED_SOON_M => Some(format!(
            "the corridor is closed: a wall across it {along_m:.1} m along"
        )),
        _ => None,
    }
}

/// A motion that has commanded the robot to move for this long without the odometry
/// showing it moved (`STALL_MOVE_M` or `STALL_TURN_DEG`) is stalled: a blocked drive, a
/// robot held by its safety zones, a driver that stopped listening. The motion is
/// stopped and answered `Aborted` (the core retries it a bounded number of times),
/// rather than running on to its deadline.
pub(super) const STALL_S: f64 = 8.0;
const STALL_MOVE_M: f64 = 0.05;
const STALL_TURN_DEG: f64 = 3.0;

/// The motion command being carried out, and when it is given up.
#[derive(Clone, Debug)]
pub(super) struct ActiveMotion {
    command: MotionCommand,
    started: Instant,
    deadline: Instant,
    /// Where the robot last showed progress, and when: the stall watch.
    progress_pose: Option<Pose2>,
    progress_at: Instant,
    /// Whether a non-zero twist has been sent since the last progress.
    commanded: bool,
    /// The level request a ride waits on.
    ride_request: Option<u64>,
}

impl ActiveMotion {
    fn new(command: &MotionCommand, limit_s: f64) -> Self {
        let now = Instant::now();
        ActiveMotion {
            command: command.clone(),
            started: now,
            deadline: now + Duration::from_secs_f64(limit_s.clamp(5.0, 3600.0)),
            progress_pose: None,
            progress_at: now,
            commanded: false,
            ride_request: None,
        }
    }

    /// Updates the stall watch with the newest odometry; whether the motion is stalled.
    fn stalled(&mut self, pose: Option<Pose2>, now: Instant) -> bool {
        let Some(pose) = pose else {
            return false;
        };
        let moved = self.progress_pose.is_none_or(|p| {
            p.distance_to(pose.x_m, pose.y_m) >= STALL_MOVE_M
                || wrap_rad(p.heading_rad - pose.heading_rad)
                    .abs()
                    .to_degrees()
                    >= STALL_TURN_DEG
        });
        if moved {
            self.progress_pose = Some(pose);
            self.progress_at = now;
            self.commanded = false;
            return false;
        }
        self.commanded && now.duration_since(self.progress_at).as_secs_f64() >= STALL_S
    }
}

impl RosWorld {
    pub(super) fn location(&self) -> Location {
        match &self.whereabouts {
            Whereabouts::Junction { .. } => Location::Junction,
            Whereabouts::Corridor { handle, follow } => {
                let along_m = self
                    .odometry
                    .map_or(0.0, |p| follow.line_coordinates(p.x_m, p.y_m).0.max(0.0));
                Location::Corridor {
                    opening: *handle,
                    along_m: (along_m * 100.0).round() / 100.0,
                }
            }
            Whereabouts::OffRoute { .. } => Location::OffRoute,
        }
    }

    /// The ways out of the junction the robot stands at, from a scan taken there (the
    /// first look after arriving; the same handles until it moves on).
    pub(super) fn openings(&mut self) -> Vec<Opening> {
        let Whereabouts::Junction { shown: None, .. } = &self.whereabouts else {
            return match &self.whereabouts {
                Whereabouts::Junction {
                    shown: Some(ways), ..
                } => ways.iter().map(opening_of).collect(),
                _ => Vec::new(),
            };
        };
        let asked = crate::ros::msgs::wall_stamp().as_secs_f64();
        let ways = match self.scan_since(asked, true) {
            Some((scan, pose)) => {
                self.stats.openings_from_scan += 1;
                let read =
                    crate::perception::scan::read_scan(&scan_view(&scan), &Default::default());
                let heading_deg = pose.heading_rad.to_degrees();
                read.openings
                    .iter()
                    .map(|w| {
                        let handle = self.next_handle;
                        self.next_handle += 1;
                        ShownWay {
                            handle,
                            bearing_deg: Some(wrap_deg(w.bearing_deg + heading_deg)),
                            width_m: if w.width_m.is_finite() {
                                w.width_m
                            } else {
                                0.0
                            },
                            level_change: 0,
                        }
                    })
                    .collect::<Vec<_>>()
            }
            None => {
                if self.stats.junctions_without_scan == 0 {
                    tracing::warn!(
                        "no laser scan on {} at the junction: the robot sees no way out \
                         (it finds corridors with its laser)",
                        self.settings.scan_topic
                    );
                }
                self.stats.junctions_without_scan += 1;
                Vec::new()
            }
        };
        let mut ways = ways;
        for way in self.level_ways_here() {
            let handle = self.next_handle;
            self.next_handle += 1;
            ways.push(ShownWay {
                handle,
                bearing_deg: way.bearing_deg.map(wrap_deg),
                width_m: 0.0,
                level_change: way.level_change,
            });
        }
        let openings = ways.iter().map(opening_of).collect();
        if let Whereabouts::Junction { shown, .. } = &mut self.whereabouts {
            *shown = Some(ways);
        }
        openings
    }

    /// Stops the robot (zero twist); called when the mission ends too. A robot stopped in
    /// a corridor stays in it, and `TakeOpening` resumes it.
    pub fn stop(&mut self) {
        self.active = None;
        self.send_twist(0.0, 0.0);
    }

    pub(super) fn drive(&mut self, command: &MotionCommand) -> MotionStatus {
        self.drain_inputs();
        match *command {
            MotionCommand::TakeOpening { opening, expect_m } => {
                self.take_opening(command, opening, expect_m)
            }
            MotionCommand::RejoinNearest => self.rejoin(command),
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => self.servo_to(command, x_m, y_m, heading_rad),
            MotionCommand::Turn { heading_rad } => self.turn_to(command, heading_rad),
        }
    }

    /// A turn on the spot to an odometry-frame heading (a look round for a door plate):
    /// where the robot is (a junction, a corridor) does not change.
    fn turn_to(&mut self, command: &MotionCommand, heading_rad: f64) -> MotionStatus {
        if !heading_rad.is_finite() {
            return MotionStatus::Blocked {
                reason: "the target heading is not finite".into(),
            };
        }
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            self.active = Some(ActiveMotion::new(command, TURN_LIMIT_S));
        }
        let Some(pose) = self.odometry else {
            return MotionStatus::Running;
        };
        self.twist_towards(
            [pose.x_m, pose.y_m, heading_rad],
            "the robot did not turn to its heading in time",
        )
    }

    fn take_opening(
        &mut self,
        command: &MotionCommand,
        handle: u64,
        expect_m: Option<f64>,
    ) -> MotionStatus {
        let follow = match &self.whereabouts {
            Whereabouts::Junction { at_m, shown } => {
                let Some(way) = shown
                    .as_ref()
                    .and_then(|ways| ways.iter().find(|w| w.handle == handle))
                else {
                    return MotionStatus::Blocked {
                        reason: format!("no opening {handle} at this junction"),
                    };
                };
                if way.level_change != 0 {
                    let change = way.level_change;
                    return self.ride(command, change);
                }
                let Some(bearing_deg) = way.bearing_deg else {
                    return MotionStatus::Blocked {
                        reason: format!("opening {handle} has no bearing"),
                    };
                };
                self.stats.corridors_followed += 1;
                CorridorFollow::new(bearing_deg, *at_m, expect_m)
            }
            Whereabouts::Corridor { handle: h, follow } if *h == handle => follow.clone(),
            Whereabouts::Corridor { handle: h, .. } => {
                return MotionStatus::Blocked {
                    reason: format!("opening {handle} is not the corridor {h} the robot is in"),
                }
            }
            Whereabouts::OffRoute { .. } => {
                return MotionStatus::Blocked {
                    reason: "off the corridors: rejoin first".into(),
                }
            }
        };
        let new_corridor = !matches!(self.whereabouts, Whereabouts::Corridor { .. });
        if new_corridor {
            // Where the corridor is expected to end (or a few metres along it), for
            // anyone watching the goal topic.
            let ahead_m = follow.expect_m.unwrap_or(follow.settings.lookahead_m);
            let [x, y] = follow.point(ahead_m, 0.0);
            self.publish_goal([x, y, follow.bearing_deg.to_radians()]);
        }
        self.whereabouts = Whereabouts::Corridor {
            handle,
            follow: follow.clone(),
        };
        if self.active.as_ref().map(|a| &a.command) != Some(command) {
            self.stop();
            let length_m = follow.expect_m.unwrap_or(follow.settings.max_m);
            let limit_s = length_m / self.settings.corridor_speed_mps.max(0.05) * 3.0 + 30.0;
            self.active = Some(ActiveMotion::new(command, limit_s));
        }
        if let Some(late) =
            self.past_deadline("the corridor was not followed to a junction in time")
        {
            return late;
        }
        let Some(pose) = self.odometry else {
            return MotionStatus::Running;
        };
        // The newest scan, at most a second old.
        let since = crate::ros::msgs::wall_stamp().as_secs_f64() - 1.0;
        let Some((scan, scan_pose)) = self.scan_since(since, false) else {
            self.send_twist(0.0, 0.0);
            if self.stats.scans_received == 0
                && self
                    .active
                    .as_ref()
                    .is_some_and(|a| a.started.elapsed() > Duration::from_secs(2))
            {
                self.stop();
                return MotionStatus::Blocked {
                    reason: format!(
                        "no laser scan on {}: corridors are followed by laser",
                        self.settings.scan_topic
                    ),
                };
            }
            return MotionStatus::Running;
        };
        match follow.step(&scan_pose, &scan_view(&scan)) {
            FollowStep::Arrived { cue, along_m } => {
                self.stop();
                match cue {
                    JunctionCue::WallAhead => self.stats.stops_wall_ahead += 1,
                    JunctionCue::SideWay => self.stats.stops_side_way += 1,
                    JunctionCue::Expected => self.stats.stops_expected += 1,
                    JunctionCue::MaxLength => self.stats.stops_max_length += 1,
                }
                tracing::debug!("junction after {along_m:.1} m ({cue:?})");
                let square = follow.wall_square_across(&scan_pose, &scan_view(&scan));
                if let Some(why) = closed_corridor(cue, along_m, follow.expect_m, square) {
                    // Not a junction: the robot goes back to the one it left, and the core
                    // hears that this way is blocked (and plans around it).
                    self.stats.corridors_closed += 1;
                    self.whereabouts = Whereabouts::OffRoute {
                        back_to: RejoinPoint::Junction {
                            at_m: follow.origin_m,
                        },
                    };
                    return MotionStatus::Blocked { reason: why };
                }
                self.whereabouts = Whereabouts::Junction {
                    at_m: [pose.x_m, pose.y_m],
                    shown: None,
                };
                MotionStatus::Done { used_s: 0.0 }
            }
            FollowStep::Drive {
                goal_m,
                approaching,
            } => {
                tracing::trace!(
                    "corridor {handle}: at ({:.2}, {:.2}) heading {:.0} deg, goal ({:.2}, {:.2}), \
                     approaching a side way: {approaching}",
                    scan_pose.x_m,
                    scan_pose.y_m,
                    scan_pose.heading_rad.to_degrees(),
                    goal_m[0],
                    goal_m[1]
                );
                let (linear, angular, reached) = servo_twist(
                    &pose,
                    goal_m[0],
                    goal_m[1],
                    follow.bearing_deg.to_radians(),
                    self.settings.corridor_speed_mps,
                );
                if reached {
                    // Parked on the follower's goal and it still says drive on: the
                    // goal is the end of the corridor as far as the robot can tell.
                    self.stop();
                    self.stats.stops_at_goal += 1;
                    self.whereabouts = Whereabouts::Junction {
                        at_m: [pose.x_m, pose.y_m],
                        shown: None,
                    };
                    return MotionStatus::Done { used_s: 0.0 };
                }
                self.drive_twist(linear, angular);
                MotionStatus::Running
            }
        }
    }
}

fn opening_of(way: &ShownWay) -> Opening {
    Opening {
        handle: way.handle,
        bearing_deg: way.bearing_deg.map(|b| (b * 10.0).round() / 10.0),
        width_m: (way.width_m * 100.0).round() / 100.0,
        level_change: way.level_change,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_well_short_of_the_expected_junction_or_right_after_setting_off_is_a_closed_corridor()
    {
        use JunctionCue::*;
        // Localized: the next junction expected at 20 m.
        assert!(closed_corridor(WallAhead, 2.6, Some(20.0), true).is_some());
        assert!(closed_corridor(WallAhead, 16.5, Some(20.0), true).is_some());
        assert!(closed_corridor(WallAhead, 17.5, Some(20.0), true).is_none());
        assert!(closed_corridor(WallAhead, 21.0, Some(20.0), true).is_none());
        // Not localized: only right after leaving the junction.
        assert!(closed_corridor(WallAhead, 2.6, None, true).is_some());
        assert!(closed_corridor(WallAhead, 12.0, None, true).is_none());
        // A wall met askew is no door.
        assert!(closed_corridor(WallAhead, 2.6, Some(20.0), false).is_none());
        assert!(closed_corridor(WallAhead, 2.6, None, false).is_none());
        // Other stops are junctions, however short.
        for cue in [SideWay, Expected, MaxLength] {
            assert!(closed_corridor(cue, 2.0, Some(20.0), true).is_none());
            assert!(closed_corridor(cue, 2.0, None, true).is_none());
        }
    }
}
