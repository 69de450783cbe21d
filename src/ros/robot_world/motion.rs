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
//! Long because corridor following, servo detours, rides and stall detection share the one
//! motion state a robot can be in; its tests sit beside it.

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

/// A level state is taken as where the robot stands when it came after the robot stopped
/// there; a junction waits this long for one (at once when the robot never sent any).
const LEVEL_STATE_WAIT: Duration = Duration::from_millis(1500);
/// A ride (lift or stairs) that has not ended after this long is given up.
const RIDE_LIMIT_S: f64 = 180.0;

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

    /// The lifts and stairs the robot says it can take from where it stands: from a level
    /// state that came after it stopped here (waiting up to [`LEVEL_STATE_WAIT`] when the
    /// robot speaks the level interface at all).
    fn level_ways_here(&mut self) -> Vec<crate::ros::levels::LevelWay> {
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
    fn ride(&mut self, command: &MotionCommand, level_change: i64) -> MotionStatus {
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

    /// A servo detour: off the corridors to an odometry-frame pose (the viewpoint).
    fn servo_to(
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
    fn rejoin(&mut self, command: &MotionCommand) -> MotionStatus {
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
    fn past_deadline(&mut self, too_late: &str) -> Option<MotionStatus> {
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
    fn drive_twist(&mut self, linear_mps: f64, angular_radps: f64) {
        if let Some(active) = self.active.as_mut() {
            if linear_mps.abs() > 1e-3 || angular_radps.abs() > 1e-3 {
                active.commanded = true;
            }
        }
        self.send_twist(linear_mps, angular_radps);
    }

    /// One step of Twist towards `[x, y, heading]` (odometry frame) for the active motion.
    fn twist_towards(&mut self, target: [f64; 3], too_late: &str) -> MotionStatus {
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

fn opening_of(way: &ShownWay) -> Opening {
    Opening {
        handle: way.handle,
        bearing_deg: way.bearing_deg.map(|b| (b * 10.0).round() / 10.0),
        width_m: (way.width_m * 100.0).round() / 100.0,
        level_change: way.level_change,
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
