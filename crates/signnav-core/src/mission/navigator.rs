//! Where to go next at a junction: the edge-choice policies of the strategies, on the
//! openings the robot sees and its own junction memory. The floor plan enters only
//! through the belief (a confident hypothesis, or the `oracle`'s known start tracked by
//! the same filter).

use super::report::EventKind;
use super::{Mission, Strategy};
use crate::bt::Status;
use crate::cue::{normalize_place_name, Cue};
use crate::geometry::{bearing_difference_deg, wrap_deg};
use crate::room_range::RoomRange;
use crate::topomap::belief::LOCALIZED_THRESHOLD;
use crate::topomap::junctions::Way;
use crate::world::{Location, MotionCommand, Opening, World};

/// A corridor within this of a wanted bearing is taken as that way.
const TAKE_WITHIN_DEG: f64 = 45.0;
/// An opening is taken for the plan's edge unless another edge of the node is nearer its
/// bearing by more than this (edges closer than this are look-alikes: a door on the
/// corridor's line, told apart by the distance to the next junction).
const OTHER_EDGE_MARGIN_DEG: f64 = 10.0;

/// The way chosen at a junction, and why.
pub(super) struct WayChoice {
    /// Index into the openings seen.
    opening: usize,
    reason: String,
    /// How far the next junction should be, when the belief chose the way.
    expect_m: Option<f64>,
    /// A board's cue chose it (the robot follows that cue on from here).
    by_cue: bool,
}

impl WayChoice {
    /// A way the local rules chose, on no board's cue.
    pub(super) fn local(opening: usize, reason: impl Into<String>) -> Self {
        WayChoice {
            opening,
            reason: reason.into(),
            expect_m: None,
            by_cue: false,
        }
    }

    /// A way a board's cue chose.
    pub(super) fn on_cue(opening: usize, reason: String) -> Self {
        WayChoice {
            by_cue: true,
            ..WayChoice::local(opening, reason)
        }
    }
}

impl<W: World> Mission<W> {
    /// The way of the robot's memory that opening `i` is.
    pub(super) fn way_of(&self, i: usize) -> Option<&Way> {
        let junction = self.junctions.get(self.junction?)?;
        junction.ways.get(*self.opening_ways.get(i)?)
    }

    /// Whether opening `i` is worth exploring (see [`Junction::is_open_way`]); openings
    /// the memory has no way for are.
    pub(super) fn way_is_open(&self, i: usize) -> bool {
        match (
            self.junction.and_then(|j| self.junctions.get(j)),
            self.opening_ways.get(i),
        ) {
            (Some(junction), Some(&w)) => junction.is_open_way(w),
            _ => true,
        }
    }

    /// Index of the opening pointing back the way the robot came (its heading + 180).
    pub(super) fn reverse_opening(&self) -> Option<usize> {
        let back = wrap_deg(self.travel_heading_deg()? + 180.0);
        self.openings
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.bearing_deg.map(|b| (i, bearing_difference_deg(b, back))))
            .filter(|(_, d)| *d <= 50.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// The level the robot is on, where the belief is confident of it.
    pub(super) fn level_known(&self) -> Option<i64> {
        self.belief
            .as_ref()
            .and_then(|b| b.level_estimate())
            .filter(|(_, p)| *p >= LOCALIZED_THRESHOLD)
            .map(|(l, _)| l)
    }

    /// Picks the opening to take at the junction the robot stands at (an index into
    /// `self.openings`), with the reason and, when the belief chose it, how far the next
    /// junction should be.
    pub(super) fn choose_way(&self) -> Result<WayChoice, String> {
        let candidates: Vec<usize> = (0..self.openings.len())
            .filter(|&i| self.way_of(i).is_none_or(|w| !w.blocked))
            .collect();
        if candidates.is_empty() {
            return Err(format!(
                "dead end: no open way at junction {}",
                self.junction.unwrap_or(0)
            ));
        }
        // A plan the robot is sure of may try a way it found blocked once more, on a
        // later visit: the block may have been a recess at the way's bearing.
        let mut plan_candidates = candidates.clone();
        if let Some(j) = self.junction {
            plan_candidates.extend((0..self.openings.len()).filter(|&i| {
                !candidates.contains(&i)
                    && self
                        .opening_ways
                        .get(i)
                        .is_some_and(|&w| self.junctions.may_retry_blocked(j, w))
            }));
        }
        if let Some((opening, reason, expect_m)) = self.way_from_belief(&plan_candidates) {
            return Ok(WayChoice {
                opening,
                reason,
                expect_m,
                by_cue: false,
            });
        }
        self.choose_way_unlocalized(&candidates)
    }

    /// A way found blocked while localized: the floor-plan edge it stands for (the edge
    /// out of the believed node nearest its bearing) and its reverse are closed, and the
    /// distances to the goal recomputed without them, so the plan goes around.
    pub(super) fn close_plan_edge_of(&mut self, opening_handle: u64) {
        let Some(top) = self.localized() else {
            return;
        };
        let Some(opening) = self
            .openings
            .iter()
            .find(|o| o.handle == opening_handle)
            .cloned()
        else {
            return;
        };
        let plan = std::sync::Arc::clone(&self.plan);
        let out = plan.outgoing_walkable(top.node).into_iter();
        let here = plan.nodes[top.node].level;
        let edge = match opening.bearing_deg {
            Some(bearing) => {
                let want = wrap_deg(bearing + top.yaw_deg);
                out.filter_map(|e| {
                    plan.edge_bearing_deg(e)
                        .map(|b| (e, bearing_difference_deg(b, want)))
                })
                .filter(|(_, d)| *d <= TAKE_WITHIN_DEG)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(e, _)| e)
            }
            // A lift or stairs: the shaft edge with the same level change.
            None => out
                .filter(|&e| plan.edge_bearing_deg(e).is_none())
                .find(|&e| plan.nodes[plan.edge_end(e)].level - here == opening.level_change),
        };
        let Some(edge) = edge else {
            return;
        };
        let (start, end) = (plan.edges[edge].start_id, plan.edges[edge].end_id);
        let reverse = plan.reverse_edge(edge);
        let mut closed = self.closed_plan_edges.clone();
        closed.insert(edge);
        closed.extend(reverse);
        let goal_nodes = plan.namesake_access_nodes(self.goal_place);
        let distances = plan.distances_avoiding(&goal_nodes, &closed);
        if !distances.get(top.node).is_some_and(|d| d.is_finite()) {
            // The plan has no other way to the goal: the blocked opening was more likely
            // a recess or a misread corridor taken for that edge than the edge itself.
            // Keep the edge; the opening stays blocked in the robot's memory, so the
            // plan is tried again by another opening or on the next visit.
            self.event(
                EventKind::Blocked,
                format!(
                    "floor-plan edge {} (node {start} to {end}) kept open: closing it would \
                     cut the goal off, so the blocked opening was likely not that edge",
                    plan.edges[edge].id
                ),
            );
            return;
        }
        self.closed_plan_edges = closed;
        self.goal_distances = distances;
        self.event(
            EventKind::Blocked,
            format!(
                "floor-plan edge {} (node {start} to {end}) closed: planning around it",
                plan.edges[edge].id
            ),
        );
    }

    /// With a confident floor-plan hypothesis: the opening along the plan's shortest path
    /// to the goal.
    fn way_from_belief(&self, candidates: &[usize]) -> Option<(usize, String, Option<f64>)> {
        // The oracle knows its start and tracks it: its best hypothesis is its position,
        // however spread the filter is; the others act only on a confident one.
        let top = match self.config.strategy {
            Strategy::Oracle => self.belief.as_ref().map(|b| b.top())?,
            _ => self.localized()?,
        };
        let plan = &self.plan;
        let first =
            plan.first_edge_avoiding(top.node, &self.goal_distances, &self.closed_plan_edges)?;
        let level_change = plan.nodes[plan.edge_end(first)].level - plan.nodes[top.node].level;
        let pick = match plan.edge_bearing_deg(first) {
            Some(b) => {
                let want = wrap_deg(b - top.yaw_deg);
                // The other corridors the plan has here, in the odometry frame: an opening
                // nearer one of them than the wanted edge is that corridor, not this edge
                // (a door 45 deg off a corridor, the door missed on this look).
                // Stairs have a bearing and a level change: the flight up and the flight
                // down often leave at one bearing, told apart only by the level change.
                let here = plan.nodes[top.node].level;
                let others: Vec<f64> = plan
                    .outgoing_walkable(top.node)
                    .into_iter()
                    .filter(|&e| e != first)
                    .filter(|&e| plan.nodes[plan.edge_end(e)].level - here == level_change)
                    .filter_map(|e| plan.edge_bearing_deg(e))
                    .map(|ob| wrap_deg(ob - top.yaw_deg))
                    .collect();
                candidates
                    .iter()
                    .copied()
                    .filter(|&i| self.openings[i].level_change == level_change)
                    .filter_map(|i| {
                        self.openings[i]
                            .bearing_deg
                            .map(|ob| (i, ob, bearing_difference_deg(ob, want)))
                    })
                    .filter(|(_, _, d)| *d <= TAKE_WITHIN_DEG)
                    .filter(|(_, ob, d)| {
                        others
                            .iter()
                            .all(|&o| bearing_difference_deg(*ob, o) + OTHER_EDGE_MARGIN_DEG >= *d)
                    })
                    .min_by(|a, b| a.2.total_cmp(&b.2))
                    .map(|(i, _, _)| i)
            }
            None => candidates.iter().copied().find(|&i| {
                self.openings[i].bearing_deg.is_none()
                    && self.openings[i].level_change == level_change
            }),
        }?;
        let (from, to) = (&plan.nodes[top.node], &plan.nodes[plan.edge_end(first)]);
        let expect_m =
            (from.level == to.level).then(|| (to.x_m - from.x_m).hypot(to.y_m - from.y_m));
        Some((
            pick,
            format!(
                "localized at node {}: shortest path to the goal",
                top.node_id
            ),
            expect_m,
        ))
    }

    /// The cue to follow from a reading: one naming the goal (or a range of room numbers
    /// that holds the goal's); else the one naming the
    /// place the floor plan puts nearest the goal, if that place is nearer the goal than
    /// the sign is. The second value names that place when it is not the goal.
    pub(super) fn best_cue(&self, cues: &[Cue]) -> Option<(Cue, Option<String>)> {
        let directional = |c: &&Cue| c.dir.iter().any(|d| d.navigation_offset_deg().is_some());
        if let Some(c) = cues
            .iter()
            .filter(directional)
            .find(|c| self.plan.cue_names_place(&c.place, self.goal_place))
        {
            return Some((c.clone(), None));
        }
        if self.config.strategy == Strategy::Mapless {
            // No board of this level has named the goal: the lifts' or stairs' directory
            // says which level it is on (`level_search`).
            let level = self.odometry.map_or(0, |p| p.level);
            let landing = cues
                .iter()
                .filter(directional)
                .find(|c| super::level_search::names_landing(&c.place))
                .filter(|_| self.level_search.wants_landing(level));
            // Else the part of the building the tour heads for (`sign_tour`).
            let part = || {
                let name = self.tour.target()?;
                cues.iter()
                    .filter(directional)
                    .find(|c| normalize_place_name(&c.place) == name)
            };
            return landing
                .or_else(part)
                .map(|c| (c.clone(), Some(c.place.clone())));
        }
        // Without a floor-plan position, any listed place nearer the goal than the
        // farthest point of the map is worth heading for.
        let here = self
            .localized_node()
            .map_or(f64::INFINITY, |n| self.goal_distances[n]);
        cues.iter()
            .filter(directional)
            .filter_map(|c| {
                // A range's doors count by the one nearest the goal.
                let d = self
                    .plan
                    .cue_target_nodes(&c.place)?
                    .iter()
                    .map(|&n| self.goal_distances[n])
                    .fold(f64::INFINITY, f64::min);
                (d < here).then_some((d, c))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.place.cmp(&b.1.place)))
            .map(|(_, c)| {
                let name = match self.plan.find_place(&c.place) {
                    Some((p, _)) if RoomRange::parse(&c.place).is_none() => {
                        self.plan.places[p].name.clone()
                    }
                    _ => c.place.clone(),
                };
                (c.clone(), Some(name))
            })
    }

    pub(super) fn choose_goal(&mut self, dt_s: f64) -> (Status, f64) {
        self.localize();
        if self.arrival_due() {
            return (Status::Running, 0.0);
        }
        let (command, reason) = match (self.location.clone(), self.look_round()) {
            (Location::OffRoute, _) => (
                MotionCommand::RejoinNearest,
                "back to the nearest junction".to_string(),
            ),
            (Location::Corridor { opening, .. }, _) => (
                MotionCommand::TakeOpening {
                    opening,
                    expect_m: self.expect_next_m,
                },
                self.last_choice_reason.clone(),
            ),
            (Location::Junction, Some(turn)) => {
                (turn, "looking round for the goal's door plate".to_string())
            }
            (Location::Junction, None) => {
                self.note_door_passed();
                let choice = self.choose_way();
                match choice {
                    Ok(WayChoice {
                        opening: i,
                        reason,
                        expect_m,
                        by_cue,
                    }) => {
                        self.expect_next_m = expect_m;
                        let junction = self.junction.unwrap_or(0);
                        let way = self.opening_ways.get(i).copied().unwrap_or(0);
                        // Counted once per choice, not per re-plan of the same one.
                        if self.leaving != Some((junction, way)) {
                            self.junctions.mark_taken(junction, way);
                            self.trail.walked(junction, way);
                            self.leaving = Some((junction, way));
                            self.last_departure = Some((junction, way));
                            // The detour back for a passed plate ends at its junction, or
                            // wherever else the robot chooses again.
                            if self
                                .door_passed
                                .is_some_and(|(j, _, k)| junction == j || junction != k)
                            {
                                self.door_passed = None;
                            }
                            // Set off the way a board pointed: its cue is spent here (the
                            // junction remembers it) and the robot keeps on that way through
                            // unsigned junctions. A board seen down the corridor interrupts
                            // the drive, so this is decided on leaving, not on arriving.
                            if by_cue {
                                self.following_cue = true;
                                if self
                                    .guidance
                                    .as_ref()
                                    .is_some_and(|g| g.anchor_junction == Some(junction))
                                {
                                    self.guidance = None;
                                }
                            }
                        }
                        (
                            MotionCommand::TakeOpening {
                                opening: self.openings[i].handle,
                                expect_m,
                            },
                            reason,
                        )
                    }
                    Err(why) => {
                        self.failure = Some(why);
                        return (Status::Failure, dt_s);
                    }
                }
            }
        };
        if self.planned.as_ref() != Some(&command) {
            if reason != self.last_choice_reason {
                let target = match &command {
                    MotionCommand::TakeOpening { opening, .. } => {
                        match self.openings.iter().find(|o| o.handle == *opening) {
                            Some(Opening {
                                bearing_deg: Some(b),
                                ..
                            }) => format!("the way at {b:.0} deg (odometry frame)"),
                            Some(o) => {
                                format!("the lift/stairs ({:+} levels)", o.level_change)
                            }
                            None => "on along the corridor".into(),
                        }
                    }
                    MotionCommand::RejoinNearest => "the nearest junction".into(),
                    MotionCommand::DriveToPose { .. } => "a pose".into(),
                    MotionCommand::Turn { heading_rad } => format!(
                        "a turn on the spot to {:.0} deg (odometry frame)",
                        heading_rad.to_degrees()
                    ),
                };
                self.event(EventKind::GoalChosen, format!("{target}: {reason}"));
            }
            self.last_choice_reason = reason;
            self.planned = Some(command);
        }
        (Status::Success, dt_s)
    }
}
