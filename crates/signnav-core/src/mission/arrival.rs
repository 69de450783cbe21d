//! Arrival: when the robot may say it stands at its goal, and the look round that finds
//! out. A door plate is read only by a camera that faces it, so the robot that stops at a
//! junction with the goal's door beside it turns to look.
//!
//! - The goal's plate read on two looks while the robot **stands** at a junction arrives.
//!   A plate read while driving is a few metres off (a camera reads one from 2-4 m): it
//!   does not arrive, it makes the robot look round at the next junction.
//! - Where no plate can be read (a wing, a lobby, an entrance, a plate that is missing),
//!   a sure belief ([`SURE_ARRIVAL`]) at one of the goal's access nodes arrives once the
//!   look round is done.
//! - A board that names the goal as here (a locational cue: "Tower B" with no arrow, at
//!   the wing's entrance) arrives at the junction the robot stands at or returns to
//!   after reading it, where the robot has no floor plan (`mapless`): that is how an
//!   area is confirmed without one. With a floor plan the board is evidence for the
//!   belief and makes the robot look round; the sure belief arrives.
//! - A plate read where the sure belief puts the robot far from the goal is distrusted
//!   ([`PLATE_VETO_M`]).

use super::report::EventKind;
use super::Mission;
use crate::cue::{place_name_similarity, PLACE_MATCH_THRESHOLD};
use crate::topomap::belief::Hypothesis;
use crate::world::{Location, MotionCommand, World, WorldRequest, WorldResponse};

/// A goal plate read where the belief is sure the robot is farther than this from the
/// goal (in a straight line, on the same level) is taken for a misread.
const PLATE_VETO_M: f64 = 15.0;

/// A goal door this near (straight line) the node the belief puts the robot at is walked
/// on to when its plate is read (a plate is legible from about 3 m).
const DOOR_ON_M: f64 = 5.0;

/// The belief's top hypothesis needs this much mass (a majority) to send the robot on
/// from a neighbouring door to the goal's. Not the sure 0.8 of an arrival: reading the
/// goal's plate from the next door is itself what halves a sure belief (the plate says
/// the goal's door is near, and both doors are), and arriving on that plate there is a
/// false arrival 1.5 m short (two offices' doors side by side).
const DOOR_ON_BELIEF: f64 = 0.5;

/// Looks reading the goal's plate (standing at the junction) that arrival takes.
const GOAL_PLATE_LOOKS: u32 = 2;

/// Quarter turns of a look round: with a 90 degree camera, three turns from the arrival
/// heading have seen every wall of the junction.
pub(super) const LOOK_TURNS: u32 = 3;

/// The belief's top hypothesis at a goal access node with this much mass (a majority)
/// makes the robot look round there (it may be at the goal's door). Not the localized
/// 0.7: where several rooms share one door node (an imported building's portal with four
/// offices round it) the belief there stays near 0.6, the goal's plate is on a side wall
/// out of a forward camera's view, and a robot that did not look round walked back and
/// forth past the goal until its time ran out.
const LOOK_WHEN_BELIEF_AT_GOAL: f64 = 0.5;

/// A belief this sure, at one of the goal's access nodes, arrives without a plate once the
/// robot has looked round.
pub const SURE_ARRIVAL: f64 = 0.8;

/// What the mission knows about arriving; reset at every junction.
#[derive(Clone, Debug, Default)]
pub(super) struct Arrival {
    /// Arrival is established (the plate twice, or the sure belief after a look).
    pub(super) arrived_here: bool,
    /// Looks that read the goal's plate standing at this junction.
    looks: u32,
    /// The goal's plate was read on the way to the next junction: look round there.
    seen_on_the_way: bool,
    /// Whether to look round at this junction (a plate was read on the way here).
    look_wanted: bool,
    /// The goal's plate was read on the way to this junction: if the look round here does
    /// not find it, the door is on the corridor just walked (or on a look-alike way
    /// beside it, [`Mission::door_passed`]).
    pub(super) plate_passed: bool,
    /// Quarter turns of the look round done at this junction.
    pub(super) turns_done: u32,
    /// The odometry heading the robot arrived with (the turns are counted from it).
    base_heading_rad: Option<f64>,
    /// The junction where a goal plate was last distrusted (one event per junction).
    vetoed_at: Option<usize>,
    /// The junction where a goal plate was read with the goal's door a node on (one
    /// event per junction).
    door_on_at: Option<usize>,
    /// A board read lately named the goal as here (locational).
    board_here: Option<BoardHere>,
}

/// A board that named the goal as here: where it stands (odometry frame, as the sighting
/// measured it; remembered, since a board above an area's entrance is out of a camera's
/// view from under it) and for how many more junctions the robot walks towards it.
#[derive(Clone, Copy, Debug)]
struct BoardHere {
    at_m: [f64; 2],
    junctions_left: u32,
}

/// Junctions a "you are here" board is walked towards before it is given up: one read
/// from a landing or a corridor's far end may lie a few junctions' walk away.
const BOARD_HERE_JUNCTIONS: u32 = 6;

/// A board naming the goal as here arrives only at a junction this near it (straight
/// line, odometry frame): "you are here" boards hang within 1 m of their place, and one
/// read from down a corridor, with the robot then sent on elsewhere, arrived at the next
/// junction whatever it was (false arrivals 4-12 m off on generated buildings).
const BOARD_HERE_M: f64 = 2.5;

impl Arrival {
    /// The robot stands at a new junction.
    pub(super) fn at_junction(&mut self, heading_rad: Option<f64>) {
        self.arrived_here = false;
        self.looks = 0;
        self.look_wanted = std::mem::take(&mut self.seen_on_the_way);
        self.plate_passed = self.look_wanted;
        self.turns_done = 0;
        self.base_heading_rad = heading_rad;
        if let Some(b) = self.board_here.as_mut() {
            b.junctions_left = b.junctions_left.saturating_sub(1);
        }
    }

    /// Look round at this junction for boards to read (a landing's directory).
    pub(super) fn look_for_boards(&mut self) {
        self.look_wanted = true;
    }

    /// A board read now names the goal as here (a locational cue).
    pub(super) fn board_says_goal_is_here(&mut self, board_m: [f64; 2]) {
        self.board_here = Some(BoardHere {
            at_m: board_m,
            // The junction the robot returns to after reading it counts as the first.
            junctions_left: BOARD_HERE_JUNCTIONS + 1,
        });
    }

    /// The bearing (odometry frame) from the robot at `odometry` to a board that named
    /// the goal as here, while the robot is not yet near it: the way to walk on.
    pub(super) fn board_here_bearing_deg(
        &self,
        odometry: Option<crate::geometry::Pose2>,
    ) -> Option<f64> {
        let (board, p) = (self.board_here.filter(|b| b.junctions_left > 0)?, odometry?);
        let [x, y] = board.at_m;
        ((p.x_m - x).hypot(p.y_m - y) > BOARD_HERE_M)
            .then(|| (y - p.y_m).atan2(x - p.x_m).to_degrees())
    }

    /// Whether a board named the goal as here at this junction or the one before.
    fn board_read_lately(&self) -> bool {
        self.board_here
            .is_some_and(|b| b.junctions_left >= BOARD_HERE_JUNCTIONS)
    }

    /// Whether the robot at `odometry` stands near the board that named the goal as here.
    fn near_board_here(&self, odometry: Option<crate::geometry::Pose2>) -> bool {
        match (self.board_here, odometry) {
            (Some(b), Some(p)) => (p.x_m - b.at_m[0]).hypot(p.y_m - b.at_m[1]) <= BOARD_HERE_M,
            _ => false,
        }
    }
}

impl<W: World> Mission<W> {
    /// Whether the robot stands at a junction (turning on the spot counts as standing).
    fn standing_at_junction(&self) -> bool {
        self.location == Location::Junction
            && self
                .active_motion
                .as_ref()
                .is_none_or(|(_, c)| matches!(c, MotionCommand::Turn { .. }))
    }

    /// Whether the robot is at its goal: see the module comment. Arrival established
    /// stays until the robot moves on.
    pub(super) fn at_goal(&mut self) -> bool {
        if self.arrival.arrived_here {
            return true;
        }
        let names = match self.call(WorldRequest::PlacePlates) {
            WorldResponse::PlacePlates { names } => names,
            _ => return false,
        };
        let goal = &self.plan.places[self.goal_place];
        let plate = names
            .iter()
            .find(|n| {
                std::iter::once(&goal.name)
                    .chain(&goal.aliases)
                    .any(|g| place_name_similarity(n, g) >= PLACE_MATCH_THRESHOLD)
                    && self.plan.find_place(n).map(|(p, _)| p) == Some(self.goal_place)
            })
            .cloned();
        let standing = self.standing_at_junction();
        // With a floor plan the board is evidence, weighed where it was read or at the
        // junction after (the belief decides); without one it arrives near the board.
        let board_here = if self.belief.is_some() {
            self.arrival.board_read_lately()
        } else {
            self.arrival.near_board_here(self.odometry)
        };
        if standing && board_here {
            // Heard once: a vetoed board is not asked about again.
            self.arrival.board_here = None;
            if self.belief.is_some() {
                // A robot with a floor plan weighs the board in its belief (a board can
                // lie: a stale or swapped "you are here") and looks round; the sure
                // belief arrives.
                self.arrival.look_wanted = true;
            } else if !self.plate_vetoed("a board naming the goal as here") {
                self.arrival.arrived_here = true;
                self.event(
                    EventKind::Plate,
                    "a board read here names the goal as here (locational): arriving".to_string(),
                );
                return true;
            }
        }
        let Some(plate) = plate else {
            if standing && self.arrival.turns_done >= LOOK_TURNS {
                if let Some(top) = self.sure_at_goal() {
                    self.arrival.arrived_here = true;
                    self.event(
                        EventKind::Plate,
                        format!(
                            "no plate of the goal here after a look round; the belief is \
                             sure the robot is at its node {} (p {:.2})",
                            top.node_id, top.probability
                        ),
                    );
                }
            }
            return self.arrival.arrived_here;
        };
        if !standing {
            // Read from a few metres off: the door is ahead, look round where the robot stops.
            if !self.arrival.seen_on_the_way {
                self.arrival.seen_on_the_way = true;
                self.event(
                    EventKind::Plate,
                    format!("plate {plate:?} read on the way: looking round at the next junction"),
                );
            }
            return false;
        }
        if self.plate_vetoed(&format!("plate {plate:?}")) || self.goal_door_is_a_node_on(&plate) {
            return false;
        }
        self.arrival.looks += 1;
        self.arrival.arrived_here = self.arrival.looks >= GOAL_PLATE_LOOKS;
        self.arrival.arrived_here
    }

    /// A plate can be misread ("Room 1401" as "Room 140"), a board's arrow read as none:
    /// where the belief is sure the robot stands far from every place of the goal's name,
    /// `what` was read is not enough to declare arrival on.
    fn plate_vetoed(&mut self, what: &str) -> bool {
        let Some(top) = self.localized() else {
            return false;
        };
        // Straight-line distance: a plate is read across a few metres, and the way round
        // to a door seen from here may be long.
        let at = &self.plan.nodes[top.node];
        let away_m = self
            .plan
            .namesake_access_nodes(self.goal_place)
            .into_iter()
            .chain(std::iter::once(self.plan.places[self.goal_place].node))
            .map(|n| &self.plan.nodes[n])
            .filter(|n| n.level == at.level)
            .map(|n| (n.x_m - at.x_m).hypot(n.y_m - at.y_m))
            .fold(f64::INFINITY, f64::min);
        if away_m <= PLATE_VETO_M {
            return false;
        }
        if self.arrival.vetoed_at != self.junction {
            self.arrival.vetoed_at = self.junction;
            self.event(
                EventKind::SuspectSign,
                format!(
                    "{what} read, but the belief puts the robot at node {} ({away_m:.0} \
                     m from the goal in a straight line, p {:.2}): not arriving on it",
                    top.node_id, top.probability
                ),
            );
        }
        true
    }

    /// Doors a few metres apart (a real corridor's offices) put the goal's plate in view
    /// from the neighbouring door: where the belief's top hypothesis (a majority,
    /// [`DOOR_ON_BELIEF`]) puts the robot at a node that is not the goal's, with one of the
    /// goal's access nodes within reading range, the robot walks on to it rather than
    /// arrive beside it.
    fn goal_door_is_a_node_on(&mut self, plate: &str) -> bool {
        let Some(top) = self
            .belief
            .as_ref()
            .map(|b| b.top())
            .filter(|t| t.probability >= DOOR_ON_BELIEF)
        else {
            return false;
        };
        let access = self.plan.namesake_access_nodes(self.goal_place);
        if access.contains(&top.node) {
            return false;
        }
        let at = &self.plan.nodes[top.node];
        let Some((door, away_m)) = access
            .iter()
            .map(|&n| (n, &self.plan.nodes[n]))
            .filter(|(_, n)| n.level == at.level)
            .map(|(i, n)| (i, (n.x_m - at.x_m).hypot(n.y_m - at.y_m)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return false;
        };
        if away_m > DOOR_ON_M {
            return false;
        }
        if self.arrival.door_on_at != self.junction {
            self.arrival.door_on_at = self.junction;
            self.event(
                EventKind::Plate,
                format!(
                    "plate {plate:?} read at node {}, but the goal's door is node {} ({away_m:.1} m on, p {:.2}): walking on to it",
                    top.node_id, self.plan.nodes[door].id, top.probability
                ),
            );
        }
        true
    }

    /// The belief's top hypothesis when it is sure the robot stands at one of the goal's
    /// access nodes (or a namesake's).
    fn sure_at_goal(&self) -> Option<Hypothesis> {
        let top = self.belief.as_ref()?.top();
        (top.probability >= SURE_ARRIVAL
            && self
                .plan
                .namesake_access_nodes(self.goal_place)
                .contains(&top.node))
        .then_some(top)
    }

    /// Whether the next arrival check will arrive (a board said the goal is here, or the
    /// robot has looked round where the sure belief puts it at the goal): it waits for
    /// that check instead of choosing a way on (the motion that brought it here ends
    /// part-way through a tick, and the tree would drive on in the rest of it).
    pub(super) fn arrival_due(&self) -> bool {
        !self.arrival.arrived_here
            && self.standing_at_junction()
            && ((self.belief.is_none() && self.arrival.near_board_here(self.odometry))
                || (self.arrival.turns_done >= LOOK_TURNS && self.sure_at_goal().is_some()))
    }

    /// The next quarter turn of a look round at this junction, when one is wanted: a goal
    /// plate was read on the way here, or the belief may put the robot at the goal.
    pub(super) fn look_round(&self) -> Option<MotionCommand> {
        if self.arrival.turns_done >= LOOK_TURNS || !self.standing_at_junction() {
            return None;
        }
        let belief_at_goal = self.belief.as_ref().is_some_and(|b| {
            let top = b.top();
            top.probability >= LOOK_WHEN_BELIEF_AT_GOAL
                && self
                    .plan
                    .namesake_access_nodes(self.goal_place)
                    .contains(&top.node)
        });
        if !(self.arrival.look_wanted || belief_at_goal) {
            return None;
        }
        let base = self
            .arrival
            .base_heading_rad
            .or(self.odometry.map(|p| p.heading_rad))?;
        let turn = std::f64::consts::FRAC_PI_2 * f64::from(self.arrival.turns_done + 1);
        Some(MotionCommand::Turn {
            heading_rad: crate::geometry::wrap_rad(base + turn),
        })
    }
}
