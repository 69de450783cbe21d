//! Sign attention: which board to read (the trigger's choice among tracked boards),
//! the perception actions (detect, servo to the canonical viewpoint, parse) and what a
//! reading puts into the map and the guidance.

use super::cue_trail::TrailTarget;
use super::report::{round3, EventKind};
use super::{dir_text, Guidance, Mission, PendingSign, SignObservation, Strategy};
use crate::bt::{Action, Status};
use crate::cue::{normalize_place_name, Cue};
use crate::geometry::Pose2;
use crate::servo::canonical_viewpoint;
use crate::topomap::belief::Belief;
use crate::world::{MotionCommand, SignSighting, World, WorldRequest, WorldResponse};

/// A reading of at most this many lines whose line for the goal is locational says the
/// robot is at the goal (`mission::arrival`).
const LOCATIONAL_ARRIVAL_MAX_LINES: usize = 2;

impl<W: World> Mission<W> {
    pub(super) fn sightings(&mut self) -> Vec<SignSighting> {
        if let Some((tick, s)) = &self.sightings_cache {
            if *tick == self.tick {
                return s.clone();
            }
        }
        let signs = match self.call(WorldRequest::Sightings) {
            WorldResponse::Sightings { signs } => {
                if self.camera_out_since.take().is_some() {
                    self.event(EventKind::Outage, "the camera answers again".into());
                }
                signs
            }
            WorldResponse::Unavailable { reason } => {
                // Nothing to see: navigation goes on by the belief and the junctions.
                if self.camera_out_since.is_none() {
                    self.camera_out_since = Some(self.t_s);
                    self.event(
                        EventKind::Outage,
                        format!("camera: {reason}; going on without sightings"),
                    );
                }
                Vec::new()
            }
            _ => Vec::new(),
        };
        self.sightings_cache = Some((self.tick, signs.clone()));
        signs
    }

    /// The sign the trigger fires on: nearest unread one not given up on.
    pub(super) fn trigger_candidate(&mut self) -> Option<SignSighting> {
        if matches!(self.config.strategy, Strategy::Explore | Strategy::Oracle) {
            return None;
        }
        let sightings = self.sightings();
        for s in &sightings {
            self.seen.insert(s.track_id);
        }
        // Only boards close by: a servo detour stays local, and a board seen down a
        // corridor is read when the robot gets near it.
        let range_m = self.config.trigger_range_m;
        let candidate = sightings
            .into_iter()
            .filter(|s| s.distance_m <= range_m)
            .filter(|s| !self.read.contains(&s.track_id))
            .filter(|s| {
                self.attempts.get(&s.track_id).copied().unwrap_or(0)
                    < self.config.max_parse_attempts
            })
            .min_by(|a, b| {
                a.distance_m
                    .total_cmp(&b.distance_m)
                    .then(a.track_id.cmp(&b.track_id))
            });
        // Asked only when there is a board to read: `top` is a pass over the belief.
        candidate.filter(|_| !self.sign_awaits_junction() && !self.sure_of_pose())
    }

    /// Whether a board read since the last junction still waits to be weighed while the
    /// belief already holds one pose (`LOCALIZED_THRESHOLD`): the belief takes signs at
    /// a junction, with the openings seen there, so until then a further board cannot
    /// make the robot sure (and pass boards by), and the robot is driving its plan, not
    /// a cue. It rejoins its way first and reads on from there if still unsure. A robot
    /// whose camera meets several boards on the approach to a junction otherwise spends
    /// its time reading them all. Unlocalized, every board in view is read (all of them
    /// are weighed at the junction). `--read-every-board` (`READ_EVERY_BOARD`) turns this
    /// off too: it reads every board.
    fn sign_awaits_junction(&self) -> bool {
        self.config.strategy == Strategy::Signs
            && self.config.skip_boards_when_sure <= 1.0
            && !self.pending_signs.is_empty()
            && self.localized().is_some()
    }

    /// Whether the belief is sure enough of the pose to pass boards by (see
    /// [`super::MissionConfig::skip_boards_when_sure`]).
    fn sure_of_pose(&self) -> bool {
        self.config.strategy == Strategy::Signs
            && self
                .belief
                .as_ref()
                .is_some_and(|b| b.top().probability >= self.config.skip_boards_when_sure)
    }

    pub(super) fn give_up_attempt(&mut self, track_id: i64, why: String) {
        *self.attempts.entry(track_id).or_insert(0) += 1;
        self.event(EventKind::ParseFailed, format!("sign {track_id}: {why}"));
        self.target = None;
        self.viewpoint = None;
    }

    pub(super) fn sign_triggered(&mut self, dt_s: f64) -> (Status, f64) {
        match self.trigger_candidate() {
            Some(s) => {
                if self.target.as_ref().map(|t| t.track_id) != Some(s.track_id) {
                    self.event(
                        EventKind::SignSeen,
                        format!(
                            "sign {} at {:.1} m, {:.0} deg off its normal",
                            s.track_id, s.distance_m, s.view_angle_deg
                        ),
                    );
                    self.viewpoint = None;
                }
                self.target = Some(s);
                (Status::Success, dt_s)
            }
            None => (Status::Failure, dt_s),
        }
    }

    pub(super) fn watch_for_signs(&mut self, dt_s: f64) -> (Status, f64) {
        match self.trigger_candidate() {
            Some(_) => (Status::Success, dt_s),
            None => (Status::Running, dt_s),
        }
    }

    pub(super) fn detect_sign(&mut self, dt_s: f64) -> (Status, f64) {
        let Some(id) = self.target.as_ref().map(|t| t.track_id) else {
            return (Status::Failure, dt_s);
        };
        match self.sightings().into_iter().find(|s| s.track_id == id) {
            Some(s) => {
                self.target = Some(s);
                (Status::Success, dt_s)
            }
            None => {
                self.give_up_attempt(id, "lost from view before detection".into());
                (Status::Failure, dt_s)
            }
        }
    }

    pub(super) fn servo_to_sign(&mut self, dt_s: f64) -> (Status, f64) {
        let Some(target) = self.target.clone() else {
            return (Status::Failure, dt_s);
        };
        if self.viewpoint.is_none() {
            match canonical_viewpoint(&target.plane, &self.config.intrinsics, &self.config.servo) {
                Ok(vp) => self.viewpoint = Some(vp),
                Err(e) => {
                    self.give_up_attempt(target.track_id, format!("no viewpoint: {e}"));
                    return (Status::Failure, dt_s);
                }
            }
        }
        let Some(vp) = self.viewpoint else {
            return (Status::Failure, dt_s);
        };
        let command = MotionCommand::DriveToPose {
            x_m: vp.x_m,
            y_m: vp.y_m,
            heading_rad: vp.heading_rad,
        };
        self.drive(Action::ServoToSign, command, dt_s)
    }

    pub(super) fn parse_sign(&mut self, dt_s: f64) -> (Status, f64) {
        let Some(target) = self.target.clone() else {
            return (Status::Failure, dt_s);
        };
        // Waiting out an outage: ask again only when the back-off is over.
        if let Some(o) = self.outage {
            if self.t_s < o.next_try_s {
                self.outage_wait_s += dt_s;
                return (Status::Running, 0.0);
            }
        }
        self.parser_calls += 1;
        let answer = self.call(WorldRequest::ReadSign {
            track_id: target.track_id,
        });
        if let WorldResponse::Unavailable { reason } = &answer {
            return self.wait_out_outage(target.track_id, reason.clone(), dt_s);
        }
        let down_since_s = self
            .outage
            .take()
            .map(|o| o.since_s)
            .into_iter()
            .chain(self.reader_down_since_s.take())
            .reduce(f64::min);
        if let Some(since_s) = down_since_s {
            self.event(
                EventKind::Outage,
                format!(
                    "the sign reader answers again after {:.0} s",
                    self.t_s - since_s
                ),
            );
        }
        match answer {
            WorldResponse::Reading {
                result: Ok(reading),
            } => {
                self.read.insert(target.track_id);
                let cues: Vec<String> = reading
                    .cues
                    .iter()
                    .map(|c| format!("{} {}", c.place, dir_text(c)))
                    .collect();
                self.event(
                    EventKind::SignRead,
                    format!(
                        "sign {}: {} cues [{}]",
                        target.track_id,
                        reading.cues.len(),
                        cues.join(", ")
                    ),
                );
                self.last_reading = Some((target, reading));
                (Status::Success, dt_s)
            }
            WorldResponse::Reading { result: Err(e) } => {
                self.give_up_attempt(target.track_id, e);
                (Status::Failure, dt_s)
            }
            other => {
                self.give_up_attempt(target.track_id, format!("no answer: {other:?}"));
                (Status::Failure, dt_s)
            }
        }
    }

    pub(super) fn update_map(&mut self, dt_s: f64) -> (Status, f64) {
        let Some((sighting, reading)) = self.last_reading.take() else {
            return (Status::Failure, dt_s);
        };
        let plane = &sighting.plane;
        let facing_deg = plane.normal[1].atan2(plane.normal[0]).to_degrees();
        let level = self.odometry.map_or(0, |p| p.level);
        let with_bearings: Vec<(Cue, Vec<f64>)> = reading
            .cues
            .iter()
            .map(|c| {
                let b = c
                    .dir
                    .world_bearings_deg(facing_deg)
                    .into_iter()
                    .map(round3)
                    .collect();
                (c.clone(), b)
            })
            .collect();
        // Where the robot read it from: the servo viewpoint it drove to (odometry frame).
        // The odometry pose is only refreshed at junctions, so it is the last junction's.
        let viewpoint = self.read_from(level);
        let plan_for_names = (self.config.strategy != Strategy::Mapless).then_some(&*self.plan);
        self.topomap.add_sign(
            plan_for_names,
            round3(self.t_s),
            sighting.track_id,
            viewpoint,
            round3(facing_deg),
            &with_bearings,
        );
        self.pending_signs.push((sighting.track_id, with_bearings));
        // A board that names the goal as here arrives (an area's name at its entrance).
        // Only a short board counts: on a long one an arrow misread as none ("WARDS right"
        // read "WARDS" alone) would end the mission at the wrong place.
        // A long board counts where it is a landing's directory (up and down arrows)
        // whose heading is the goal ("you are here": the landing itself) and every other
        // line has its arrow. A junction board's locational line does not: read from
        // the next corridor it arrived at the wrong junction.
        let names_goal_here = |c: &Cue| {
            c.dir.is_locational()
                && self.plan.find_place(&c.place).map(|(p, _)| p) == Some(self.goal_place)
        };
        let heading_here = reading.cues.first().is_some_and(names_goal_here)
            && reading.cues[1..].iter().all(|c| !c.dir.is_locational())
            && reading.cues.iter().any(|c| c.dir.vertical_sense() != 0);
        // Without a floor plan, a room (a place with a door plate) is arrived at by its
        // plate: a junction board that lists it as here stands metres from its door, and
        // one whose arrow was misread as none names a room further on. A department's
        // name over its entrance (a board of that one line) arrives too: its plate may be
        // missing.
        let goal = &self.plan.places[self.goal_place];
        let plate_says = self.config.strategy == Strategy::Mapless && !goal.is_area();
        let name_board = goal.is_department()
            && reading.cues.len() == 1
            && reading.cues.iter().any(names_goal_here);
        if (!plate_says
            && ((reading.cues.len() <= LOCATIONAL_ARRIVAL_MAX_LINES
                && reading.cues.iter().any(names_goal_here))
                || heading_here))
            || (plate_says && name_board)
        {
            let [x, y, _] = sighting.plane.centroid_m;
            self.arrival.board_says_goal_is_here([x, y]);
        }
        let names_goal = reading
            .cues
            .iter()
            .any(|c| self.plan.cue_names_place(&c.place, self.goal_place));
        self.level_search.on_board(level, &reading.cues, names_goal);
        if self.config.strategy == Strategy::Mapless {
            self.tour.on_board(&reading.cues, names_goal);
        }
        let mut followed = None;
        if let Some((cue, via)) = self.best_cue(&reading.cues) {
            let bearings = cue.dir.world_bearings_deg(facing_deg);
            if !bearings.is_empty() {
                followed = reading.cues.iter().position(|c| *c == cue);
                let what = match &via {
                    None => super::report::FOLLOWING_TO_THE_GOAL.to_string(),
                    Some(name) if self.config.strategy != Strategy::Mapless => {
                        format!("following it to {name:?}, the listed place nearest the goal")
                    }
                    Some(name) if super::level_search::names_landing(name) => format!(
                        "following it to {name:?}, to read the landing's directory: boards of this level left the goal out"
                    ),
                    Some(name) => format!(
                        "following it to {name:?}: no board has named the goal, this part of the building's may"
                    ),
                };
                self.event(
                    EventKind::GoalCue,
                    format!(
                        "sign {} says {:?} is {} (bearing {:.0} deg, odometry frame): {what}",
                        sighting.track_id,
                        cue.place,
                        dir_text(&cue),
                        bearings[0]
                    ),
                );
                let target = match &via {
                    None => TrailTarget::Goal,
                    Some(name) => TrailTarget::Place(normalize_place_name(name)),
                };
                self.trail.follow(target.clone());
                // Boards read from one spot before the robot is back at its junction
                // stand at that junction: their arrows for the same target count too.
                let other_boards_deg = match self.guidance.take() {
                    Some(old) if old.anchor_junction.is_none() && old.target == target => {
                        old.boards_deg()
                    }
                    _ => Vec::new(),
                };
                self.guidance = Some(Guidance {
                    target,
                    anchor_junction: None,
                    names_goal: via.is_none(),
                    bearings_deg: bearings,
                    other_boards_deg,
                    track_id: sighting.track_id,
                    cue,
                });
                self.following_cue = false;
            }
        }
        self.observations.push(SignObservation {
            t_s: round3(self.t_s),
            track_id: sighting.track_id,
            pose: viewpoint,
            true_pose: self.last_truth,
            plane: sighting.plane.clone(),
            reading,
            followed,
        });
        self.target = None;
        self.viewpoint = None;
        (Status::Success, dt_s)
    }

    /// The pose a sign was read from: the servo viewpoint when the robot drove to one, else
    /// its last odometry pose (odometry frame).
    fn read_from(&self, level: i64) -> Pose2 {
        match (self.viewpoint, self.odometry) {
            (Some(vp), _) => Pose2 {
                x_m: vp.x_m,
                y_m: vp.y_m,
                heading_rad: vp.heading_rad,
                level,
            },
            (None, Some(odometry)) => odometry,
            (None, None) => Pose2 {
                x_m: 0.0,
                y_m: 0.0,
                heading_rad: 0.0,
                level,
            },
        }
    }

    /// The sign reader did not answer: wait with a doubling back-off, saying so, and
    /// give the sign up once the outage has lasted `OUTAGE_GIVE_UP_S`.
    fn wait_out_outage(&mut self, track_id: i64, reason: String, dt_s: f64) -> (Status, f64) {
        use super::{Outage, OUTAGE_FIRST_WAIT_S, OUTAGE_GIVE_UP_S, OUTAGE_MAX_WAIT_S};
        // Waited out once already and still down: this board is not worth another wait.
        if let (None, Some(since_s)) = (self.outage, self.reader_down_since_s) {
            self.give_up_attempt(
                track_id,
                format!(
                    "the sign reader is still down ({:.0} s now: {reason}); not waiting again",
                    self.t_s - since_s
                ),
            );
            return (Status::Failure, dt_s);
        }
        let o = match self.outage {
            None => Outage {
                since_s: self.t_s,
                next_try_s: self.t_s + OUTAGE_FIRST_WAIT_S,
                backoff_s: OUTAGE_FIRST_WAIT_S,
            },
            Some(o) => {
                let backoff_s = (o.backoff_s * 2.0).min(OUTAGE_MAX_WAIT_S);
                Outage {
                    next_try_s: self.t_s + backoff_s,
                    backoff_s,
                    ..o
                }
            }
        };
        if self.t_s - o.since_s >= OUTAGE_GIVE_UP_S {
            self.outage = None;
            self.reader_down_since_s = Some(o.since_s);
            self.give_up_attempt(
                track_id,
                format!(
                    "the sign reader has not answered for {:.0} s ({reason})",
                    self.t_s - o.since_s
                ),
            );
            return (Status::Failure, dt_s);
        }
        self.event(
            EventKind::Outage,
            format!(
                "sign reader: {reason}; asking again in {:.0} s",
                o.backoff_s
            ),
        );
        self.outage = Some(o);
        self.outage_wait_s += dt_s;
        (Status::Running, 0.0)
    }
}

/// Weighs the signs read since the last junction into the belief, in read order, and says
/// which of them it found suspect or discounted (tracker id, why).
pub(super) fn weigh_signs(belief: &mut Belief, pending: Vec<PendingSign>) -> Vec<(i64, String)> {
    use crate::topomap::belief::SignVerdict;
    let mut suspects = Vec::new();
    for (track_id, cues) in pending {
        let why = match belief.sign_update(&cues) {
            SignVerdict::Suspect { agreement } => Some(format!(
                "sign {track_id}: {:.0}% of its cues agree with the floor plan where the \
                 robot surely is; left out of the belief",
                agreement * 100.0
            )),
            SignVerdict::Discounted { best_agreement } => Some(format!(
                "sign {track_id}: at best {:.0}% of its cues agree with the floor plan at \
                 any pose the earlier evidence leaves plausible; weighed in weakly",
                best_agreement * 100.0
            )),
            SignVerdict::Applied { .. } | SignVerdict::NothingKnown => None,
        };
        suspects.extend(why.map(|why| (track_id, why)));
    }
    suspects
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::{parse_floor_plan, FloorPlan, DEFAULT_MAP_GEOJSON};
    use std::sync::Arc;

    /// A sign's cues as read with the odometry frame aligned with the map.
    fn read(plan: &FloorPlan, sign_index: usize) -> PendingSign {
        let sign = &plan.signs[sign_index];
        let cues = sign
            .cues
            .iter()
            .map(|c| (c.clone(), c.dir.world_bearings_deg(sign.facing_deg)))
            .collect();
        (sign_index as i64, cues)
    }

    /// Two boards read before the next junction are both weighed, in read order: a
    /// second read used to replace the first, whose evidence the belief never saw.
    #[test]
    fn every_sign_read_before_a_junction_is_weighed_there() {
        let plan = Arc::new(parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").unwrap());
        let mut both = Belief::uniform_on_level(Arc::clone(&plan), 0);
        let suspects = weigh_signs(&mut both, vec![read(&plan, 0), read(&plan, 2)]);
        let mut one_by_one = Belief::uniform_on_level(Arc::clone(&plan), 0);
        one_by_one.sign_update(&read(&plan, 0).1);
        one_by_one.sign_update(&read(&plan, 2).1);
        let mut last_only = Belief::uniform_on_level(Arc::clone(&plan), 0);
        last_only.sign_update(&read(&plan, 2).1);
        assert!(suspects.is_empty(), "{suspects:?}");
        assert_eq!(both.top(), one_by_one.top());
        let n2 = plan.node_index(2).unwrap();
        assert_eq!(
            both.probability_of(n2, 0.0),
            one_by_one.probability_of(n2, 0.0)
        );
        assert_ne!(
            both.probability_of(n2, 0.0),
            last_only.probability_of(n2, 0.0),
            "the first sign left no trace"
        );
        assert!(weigh_signs(&mut both, Vec::new()).is_empty());
    }
}
