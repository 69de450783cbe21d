//! The local rules of way choice: what the robot does at a junction when its belief
//! does not say which way the goal is (no floor plan, or not localized yet). In order:
//! level changes towards the goal's level, a passed goal plate gone back for, a "you are
//! here" board walked towards, a board's arrow (the boards of one junction weighed
//! together), keeping on the way an arrow pointed through unsigned junctions (a turn not
//! tried yet when the straight way was walked and a board sent the robot back), then
//! exploration of the robot's own junction memory.

use super::arrow_grounding::{self, WayOut};
use super::navigator::WayChoice;
use super::{dir_text, Mission, Strategy};
use crate::geometry::bearing_difference_deg;
use crate::world::World;

/// A cue's bearing matches a corridor within this.
pub(super) const CUE_CORRIDOR_DEG: f64 = 60.0;
/// Ways leaving a junction this close in bearing look alike (a door on a corridor's own
/// line): the goal's plate passed on one is behind the other.
const DOOR_TWIN_DEG: f64 = 12.0;

impl<W: World> Mission<W> {
    /// The local rules, when the belief does not say which way the goal is.
    pub(super) fn choose_way_unlocalized(&self, candidates: &[usize]) -> Result<WayChoice, String> {
        let taken = |i: usize| self.way_of(i).map_or(0, |w| w.taken);
        // At the goal's node the plan has no first edge: the tree notices the plate on
        // its next look; meanwhile the choice falls through to the local rules.
        let reverse = self.reverse_opening();
        let heading = self.travel_heading_deg();
        let diff = |i: usize, bearing: f64| {
            self.openings[i]
                .bearing_deg
                .map_or(90.0, |b| bearing_difference_deg(b, bearing))
        };
        let here_level = self.level_known();
        // The goal's level: where the nearest place of its name is, this one when one is.
        let goal_levels: Vec<i64> = self
            .plan
            .namesake_access_nodes(self.goal_place)
            .iter()
            .map(|&n| self.plan.nodes[n].level)
            .collect();
        let goal_level = here_level
            .filter(|l| goal_levels.contains(l))
            .or(goal_levels.first().copied())
            .unwrap_or_default();
        // Vertical moves: take the lift or stairs towards the goal's level when one is here.
        if let Some(here) = here_level.filter(|&l| l != goal_level) {
            if let Some(&i) = candidates.iter().find(|&&i| {
                let change = self.openings[i].level_change;
                change != 0
                    && (here + change - goal_level).abs() < (here - goal_level).abs()
                    && taken(i) < self.config.max_edge_visits
            }) {
                return Ok(WayChoice::local(
                    i,
                    format!("changing level towards level {goal_level}"),
                ));
            }
        }
        // The goal's plate was read on the way here and is not here: back to the junction
        // the robot came from, and there the look-alike way beside the one it took.
        if let Some((j, w, k)) = self.door_passed {
            if self.junction == Some(j) {
                let twin_of = self
                    .junctions
                    .get(j)
                    .and_then(|jn| jn.ways.get(w))
                    .and_then(|way| way.bearing_deg);
                let twin = twin_of.and_then(|b| {
                    candidates
                        .iter()
                        .copied()
                        .filter(|&i| {
                            self.opening_ways.get(i) != Some(&w)
                                && self.openings[i].level_change == 0
                                && diff(i, b) <= DOOR_TWIN_DEG
                                && taken(i) < self.config.max_edge_visits
                        })
                        .min_by_key(|&i| (taken(i), (diff(i, b) * 10.0) as i64, i))
                });
                if let Some(i) = twin {
                    return Ok(WayChoice::local(
                        i,
                        "the look-alike way beside the one that passed the goal's plate",
                    ));
                }
            } else if self.junction == Some(k) {
                // The way back is the one the memory knows leads to `j` (the robot's
                // heading after a look round says nothing of where it came from).
                let back = candidates
                    .iter()
                    .copied()
                    .find(|&i| self.way_of(i).is_some_and(|w| w.leads_to == Some(j)))
                    .or(reverse.filter(|r| candidates.contains(r)));
                if let Some(r) = back {
                    return Ok(WayChoice::local(
                        r,
                        "back to the goal's plate, passed on the way",
                    ));
                }
            }
        }
        // A board named the goal as here, and the robot came back to another junction:
        // walk on towards the board.
        if let Some(bearing) = self.arrival.board_here_bearing_deg(self.odometry) {
            let toward = candidates
                .iter()
                .copied()
                .filter(|&i| {
                    self.openings[i].level_change == 0
                        && taken(i) < self.config.max_edge_visits
                        && diff(i, bearing) <= CUE_CORRIDOR_DEG
                })
                .min_by(|&a, &b| diff(a, bearing).total_cmp(&diff(b, bearing)));
            if let Some(i) = toward {
                return Ok(WayChoice::local(
                    i,
                    "towards the board that named the goal as here",
                ));
            }
        }
        let junction = self.junction;
        let guidance = self
            .guidance
            .as_ref()
            .filter(|g| g.anchor_junction.is_some() && g.anchor_junction == junction)
            .or_else(|| {
                junction
                    .and_then(|j| self.remembered_cues.get(&j))
                    .map(|(_, g)| g)
            });
        if let Some(g) = guidance {
            // An up or down arrow where a way leads up or down is that way (a landing's
            // directory); elsewhere it is straight on, as on overhead boards.
            let reason = format!(
                "cue {:?} {} on sign {}",
                g.cue.place,
                dir_text(&g.cue),
                g.track_id
            );
            let sense = g.cue.dir.vertical_sense();
            let vertical = candidates
                .iter()
                .copied()
                .filter(|&i| {
                    sense != 0
                        && self.openings[i].level_change.signum() == sense
                        && taken(i) < self.config.max_edge_visits
                })
                .min_by_key(|&i| (self.openings[i].level_change.abs(), i));
            if let Some(i) = vertical {
                return Ok(WayChoice::on_cue(i, reason));
            }
            // A board's arrows left, right and on point along corridors of its level
            // (`arrow_grounding`), with every board of this junction naming the target.
            let ways: Vec<WayOut> = candidates
                .iter()
                .map(|&i| WayOut {
                    index: i,
                    bearing_deg: self.openings[i].bearing_deg,
                    level_change: self.openings[i].level_change,
                })
                .collect();
            let boards: Vec<&[f64]> = std::iter::once(&g.bearings_deg)
                .chain(&g.other_boards_deg)
                .map(Vec::as_slice)
                .collect();
            if let Some(i) = arrow_grounding::ground(&ways, &boards, CUE_CORRIDOR_DEG)
                .filter(|&i| taken(i) < self.config.max_edge_visits)
            {
                return Ok(WayChoice::on_cue(i, reason));
            }
        }
        // Keeping on the way a cue pointed stays on the level: a lift or stairs is taken
        // on an up or down arrow, not because it lies straight ahead.
        let forward: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&i| Some(i) != reverse && self.openings[i].level_change == 0)
            .collect();
        if self.following_cue {
            // Ways not yet walked towards the cue's target, and not back to a board that
            // sends the robot here again: the way on is one of the others.
            let on_trail = |i: usize| {
                let untried = match (junction, self.opening_ways.get(i)) {
                    (Some(j), Some(&w)) => !self.trail.tried(j, w),
                    _ => true,
                };
                untried && !self.returns_by_cue(i)
            };
            if let Some(h) = heading {
                let straight = forward
                    .iter()
                    .copied()
                    .filter(|&i| diff(i, h) <= CUE_CORRIDOR_DEG && taken(i) < 2 && on_trail(i))
                    .min_by(|&a, &b| diff(a, h).total_cmp(&diff(b, h)).then(a.cmp(&b)));
                if let Some(i) = straight {
                    return Ok(WayChoice::local(i, "keeping on the way the cue pointed"));
                }
            }
            // No way straight on, or it was walked and a board further on sent the
            // robot back: the turn it missed is one not walked towards the target yet.
            let turn = forward
                .iter()
                .copied()
                .filter(|&i| taken(i) < self.config.max_edge_visits && on_trail(i))
                .min_by_key(|&i| ((heading.map_or(0.0, |h| diff(i, h)) * 10.0) as i64, i));
            if let Some(i) = turn {
                return Ok(WayChoice::local(
                    i,
                    "a turn not tried yet on the way the cue pointed",
                ));
            }
        }
        // Explore: a way never taken here, else back along known ways to the nearest
        // junction that still has one (the robot's own memory of where it has walked).
        let leaves_goal_level =
            |i: usize| here_level == Some(goal_level) && self.openings[i].level_change != 0;
        // With no floor plan the goal's level is unknown: a level is explored before the
        // robot leaves it (the landings' directories send it up or down).
        let mapless = self.config.strategy == Strategy::Mapless;
        let fresh = candidates
            .iter()
            .copied()
            .filter(|&i| self.way_is_open(i) && !leaves_goal_level(i))
            .min_by_key(|&i| {
                (
                    mapless && self.openings[i].level_change != 0,
                    Some(i) == reverse,
                    (heading.map_or(0.0, |h| diff(i, h)) * 10.0) as i64,
                    i,
                )
            });
        if let Some(i) = fresh {
            return Ok(WayChoice::local(i, "exploring a way not taken yet"));
        }
        let from = self.junction.ok_or("no junction to explore from")?;
        let on_goal_level = |j: &crate::topomap::junctions::Junction| {
            // Levels relative to the start are comparable to the goal's once the belief
            // knows the level the robot is on.
            match (here_level, self.junctions.get(from)) {
                (Some(here), Some(cur)) => here - cur.level + j.level == goal_level,
                // With no floor plan, the level the robot is on is searched before it
                // leaves it: a lift is taken on a board's up or down arrow, not because
                // the nearest untried way lies beyond it.
                (None, Some(cur)) if mapless => j.level == cur.level,
                _ => true,
            }
        };
        let way = self.junctions.way_to_frontier(from, on_goal_level);
        match way.and_then(|w| self.opening_ways.iter().position(|&x| x == w)) {
            Some(i) if candidates.contains(&i) => {
                Ok(WayChoice::local(i, "heading back to ways not taken yet"))
            }
            _ => {
                // Nothing left untried in the robot's memory. The memory is only as good
                // as its looks: an opening missed on every pass, or two junctions taken
                // for one, hides the way on. Walk known ways again, least walked first,
                // each at most `max_edge_visits` times, so the search ends.
                candidates
                    .iter()
                    .copied()
                    .filter(|&i| taken(i) < self.config.max_edge_visits && !leaves_goal_level(i))
                    .min_by_key(|&i| {
                        (
                            taken(i),
                            Some(i) == reverse,
                            (heading.map_or(0.0, |h| diff(i, h)) * 10.0) as i64,
                            i,
                        )
                    })
                    .map(|i| {
                        WayChoice::local(
                            i,
                            "no way left untried: walking known ways again (a missed opening may show)",
                        )
                    })
                    .ok_or_else(|| {
                        "explored every reachable way without finding the goal".into()
                    })
            }
        }
    }

    /// At a junction after a look round: if the goal's plate was read on the way here and
    /// the look round did not find it, the door lies on the corridor just walked; go
    /// back for it ([`Mission::door_passed`]), a bounded number of times.
    pub(super) fn note_door_passed(&mut self) {
        if !std::mem::take(&mut self.arrival.plate_passed)
            || self.door_detours >= super::MAX_DOOR_DETOURS
        {
            return;
        }
        if let (Some((j, w)), Some(k)) = (self.last_departure, self.junction) {
            if j != k {
                self.door_passed = Some((j, w, k));
                self.door_detours += 1;
            }
        }
    }

    /// Whether opening `i` leads (as the robot's memory knows) to a junction whose board
    /// names the target being followed and points back along the same corridor: taking
    /// it walks between two boards that send the robot to each other.
    fn returns_by_cue(&self, i: usize) -> bool {
        let (Some(here), Some(target)) = (self.junction, self.trail.target()) else {
            return false;
        };
        let Some(next) = self.way_of(i).and_then(|w| w.leads_to) else {
            return false;
        };
        let Some((_, g)) = self.remembered_cues.get(&next) else {
            return false;
        };
        let Some(there) = self.junctions.get(next) else {
            return false;
        };
        if &g.target != target {
            return false;
        }
        let closest = |b: f64| {
            g.bearings_deg
                .iter()
                .map(|&x| bearing_difference_deg(b, x))
                .fold(f64::INFINITY, f64::min)
        };
        there
            .ways
            .iter()
            .filter(|w| w.level_change == 0)
            .filter_map(|w| w.bearing_deg.map(|b| (closest(b), w)))
            .filter(|(d, _)| *d <= CUE_CORRIDOR_DEG)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .is_some_and(|(_, w)| w.leads_to == Some(here))
    }
}
