//! How a robot with no floor plan searches a building whose boards do not name its goal:
//! as a visitor does, it follows the signs to a far part of the building instead of
//! trying every corridor round where it stands. A board lists what lies near it
//! (departments within a walk, rooms by range) and the building's major parts from
//! anywhere (wings, towers, entrances); a goal on no board is not near, so the robot
//! picks a wing or entrance the boards name, follows the chain of boards to it, reading
//! every board on the way, and from there the next one. Each chain is a long walk through
//! corridors it has not seen, along the corridors the signage leads walkers through,
//! where the boards that name the goal stand.
//!
//! The tour ends for good once a board names the goal (the goal's own chain takes over);
//! a part is done when its "you are here" board is read, or given up after
//! [`MAX_BOARDS_PER_PART`] boards led towards it without arriving (a name board missed, a
//! chain broken). Names are compared as read ([`normalize_place_name`]): without a floor
//! plan the robot knows a wing only by the word on the board.

use crate::cue::{normalize_place_name, Cue};
use std::collections::BTreeSet;

/// Boards read without the goal on them before the tour starts: the first boards near
/// the start name the nearest places, so a goal round the corner is looked for nearby
/// first.
pub(super) const BOARDS_BEFORE_TOUR: u32 = 2;

/// Boards that may point towards one part before the robot gives it up.
pub(super) const MAX_BOARDS_PER_PART: u32 = 12;

/// Parts visited or given up, at most: a building has far fewer wings and entrances (the
/// bound keeps a run that never ends from growing the set without limit).
const MAX_PARTS: usize = 256;

/// Words that make a sign's line a part of the building signed from afar (what a visitor
/// reads as "a wing", whatever the building calls it).
const PART_WORDS: [&str; 10] = [
    "TOWER",
    "WING",
    "BLOCK",
    "BUILDING",
    "ZONE",
    "PAVILION",
    "EXIT",
    "ENTRANCE",
    "CONCOURSE",
    "ATRIUM",
];

/// Whether a line as read names a part of the building (a word of it says so).
pub(super) fn names_part(place: &str) -> bool {
    place.split(|c: char| !c.is_alphanumeric()).any(|word| {
        let word = normalize_place_name(word);
        PART_WORDS.contains(&word.as_str())
    })
}

/// Whether a cue points somewhere: an arrow, and no "you are here" among its directions.
fn has_arrow(cue: &Cue) -> bool {
    !cue.dir.is_locational() && cue.dir.iter().any(|d| d.navigation_offset_deg().is_some())
}

/// The tour's state: where it is heading and where it has been.
#[derive(Clone, Debug, Default)]
pub(super) struct SignTour {
    /// Boards read without the goal on them, before any named it.
    unhelpful_boards: u32,
    /// A board named the goal: the tour is over.
    goal_signed: bool,
    /// The part headed for (normalized name) and the boards that pointed to it so far.
    heading_for: Option<(String, u32)>,
    /// Parts arrived at or given up (normalized names).
    done: BTreeSet<String>,
}

impl SignTour {
    /// A board was read: whether one of its cues names the goal. Updates the part headed
    /// for (arrived at, given up, or a new one from this board's lines) and returns it.
    pub(super) fn on_board(&mut self, cues: &[Cue], names_goal: bool) -> Option<&str> {
        if names_goal || self.goal_signed {
            self.goal_signed = true;
            self.heading_for = None;
            return None;
        }
        self.unhelpful_boards = self.unhelpful_boards.saturating_add(1);
        // A part's own board ("you are here", a short board naming it with no arrow).
        let here: Vec<String> = cues
            .iter()
            .filter(|c| c.dir.is_locational())
            .map(|c| normalize_place_name(&c.place))
            .collect();
        for name in &here {
            if names_part(name) && self.done.len() < MAX_PARTS {
                self.done.insert(name.clone());
            }
        }
        let listed = |name: &str| {
            cues.iter()
                .any(|c| has_arrow(c) && normalize_place_name(&c.place) == name)
        };
        if let Some((name, boards)) = self.heading_for.take() {
            let arrived = here.contains(&name);
            if !arrived && boards < MAX_BOARDS_PER_PART {
                if listed(&name) {
                    self.heading_for = Some((name, boards + 1));
                    return self.target();
                }
                // Not on this board: another board of the chain names it further on;
                // keep it, without counting this board for it.
                self.heading_for = Some((name, boards));
                return self.target();
            }
            if self.done.len() < MAX_PARTS {
                self.done.insert(name);
            }
        }
        if self.unhelpful_boards < BOARDS_BEFORE_TOUR {
            return None;
        }
        self.pick(cues);
        self.target()
    }

    /// The part headed for, if any.
    pub(super) fn target(&self) -> Option<&str> {
        self.heading_for.as_ref().map(|(name, _)| name.as_str())
    }

    /// A new part from this board's lines: one not visited nor given up, pointed to by an
    /// arrow that does not send the robot back where it came from where there is such a
    /// one; of those the last listed (boards list nearest first: the farthest part, the
    /// longest walk through corridors not seen yet).
    fn pick(&mut self, cues: &[Cue]) {
        let candidates: Vec<(&Cue, bool)> = cues
            .iter()
            .filter(|c| {
                has_arrow(c)
                    && names_part(&c.place)
                    && !self.done.contains(&normalize_place_name(&c.place))
            })
            .map(|c| {
                let back = c.dir.iter().all(|d| {
                    d.navigation_offset_deg()
                        .is_some_and(|off| off.abs() > 135.0 - 1e-9)
                });
                (c, back)
            })
            .collect();
        let choice = candidates
            .iter()
            .rev()
            .find(|(_, back)| !back)
            .or(candidates.last())
            .map(|(c, _)| normalize_place_name(&c.place));
        self.heading_for = choice.map(|name| (name, 1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::{Direction, Directions, Label};

    fn cue(place: &str, dir: Direction) -> Cue {
        Cue {
            place: place.into(),
            label: Label::Text,
            dir: Directions::one(dir),
        }
    }

    #[test]
    fn parts_are_named_by_a_word() {
        assert!(names_part("Tower B"));
        assert!(names_part("EAST WING"));
        assert!(names_part("Exit 12"));
        assert!(names_part("Main Entrance"));
        assert!(!names_part("Cardiology"));
        assert!(!names_part("Rooms 201 to 212"));
        assert!(!names_part("Towers Cafe"), "a word, not a prefix");
    }

    #[test]
    fn the_tour_heads_for_the_farthest_part_not_behind_and_ends_when_the_goal_is_signed() {
        let mut tour = SignTour::default();
        let board = [
            cue("Cafe", Direction::Left),
            cue("Tower A", Direction::Right),
            cue("Tower C", Direction::Straight),
            cue("Tower D", Direction::Back),
        ];
        assert_eq!(
            tour.on_board(&board, false),
            None,
            "the first board: nearby first"
        );
        assert_eq!(tour.on_board(&board, false), Some("TOWERC"));
        // Its own board: arrived, the next part.
        let here = [cue("Tower C", Direction::Locational)];
        assert_eq!(tour.on_board(&here, false), None);
        assert_eq!(tour.on_board(&board, false), Some("TOWERA"));
        // The goal signed: the tour is over, whatever boards say after.
        assert_eq!(tour.on_board(&board, true), None);
        assert_eq!(tour.on_board(&board, false), None);
    }

    #[test]
    fn a_part_never_reached_is_given_up_and_a_board_without_it_keeps_it() {
        let mut tour = SignTour::default();
        let board = [
            cue("Tower A", Direction::Right),
            cue("Tower B", Direction::Left),
        ];
        tour.on_board(&board, false);
        assert_eq!(tour.on_board(&board, false), Some("TOWERB"));
        let other = [cue("Cafe", Direction::Left)];
        assert_eq!(tour.on_board(&other, false), Some("TOWERB"));
        for _ in 1..MAX_BOARDS_PER_PART {
            assert_eq!(tour.on_board(&board, false), Some("TOWERB"));
        }
        assert_eq!(tour.on_board(&board, false), Some("TOWERA"), "given up");
    }
}
