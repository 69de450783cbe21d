//! How a robot with no floor plan looks for a goal that the boards of its level do not
//! name: as a visitor does, it walks to the lifts or stairs (every board of a level signs
//! them) and reads the landing's directory, which says what lies up and what lies down.
//! A directory that does not name the goal means the goal is on this level, or signed
//! nowhere: the robot explores the level and does not go back to the lifts for it.

use crate::cue::{normalize_place_name, Cue};
use std::collections::{BTreeMap, BTreeSet};

/// Boards read on a level without the goal on them before the robot heads for a landing:
/// the first board or two near the start name the nearest places, so a goal on the same
/// level but out of their reach is not yet reason to change levels.
pub(super) const BOARDS_BEFORE_LANDING: u32 = 2;

/// What the robot has read on each level (levels as its odometry counts them).
#[derive(Clone, Debug, Default)]
pub(super) struct LevelSearch {
    /// Boards read on each level that did not name the goal.
    unhelpful_boards: BTreeMap<i64, u32>,
    /// Levels whose landing directory was read without the goal on it.
    directory_read: BTreeSet<i64>,
}

impl LevelSearch {
    /// A board read on `level`: whether one of its cues names the goal, whether it is a
    /// landing's directory (an up or down arrow).
    pub(super) fn on_board(&mut self, level: i64, cues: &[Cue], names_goal: bool) {
        if names_goal {
            return;
        }
        *self.unhelpful_boards.entry(level).or_insert(0) += 1;
        if cues.iter().any(|c| c.dir.vertical_sense() != 0) {
            self.directory_read.insert(level);
        }
    }

    /// Whether the robot should head for a lift or stairs on `level` to read its
    /// directory.
    pub(super) fn wants_landing(&self, level: i64) -> bool {
        !self.directory_read.contains(&level)
            && self.unhelpful_boards.get(&level).copied().unwrap_or(0) >= BOARDS_BEFORE_LANDING
    }
}

/// Whether a place name as read is a lift, stairs or escalator (a word of it says so):
/// what a visitor looks for on a board to change levels.
pub(super) fn names_landing(place: &str) -> bool {
    place.split(|c: char| !c.is_alphanumeric()).any(|word| {
        matches!(
            normalize_place_name(word).as_str(),
            "LIFT"
                | "LIFTS"
                | "ELEVATOR"
                | "ELEVATORS"
                | "STAIRS"
                | "STAIRCASE"
                | "ESCALATOR"
                | "ESCALATORS"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::Direction;

    #[test]
    fn a_directory_without_the_goal_ends_the_search_for_a_landing_on_its_level() {
        let mut search = LevelSearch::default();
        let board = [Cue::text("Cafe", Direction::Left)];
        search.on_board(0, &board, false);
        assert!(!search.wants_landing(0), "one board is not enough");
        search.on_board(0, &board, true);
        assert!(
            !search.wants_landing(0),
            "a board naming the goal does not count"
        );
        search.on_board(0, &board, false);
        assert!(search.wants_landing(0));
        assert!(!search.wants_landing(1), "levels are counted apart");
        search.on_board(0, &[Cue::text("Bakery", Direction::Up)], false);
        assert!(!search.wants_landing(0), "the directory was read");
    }

    #[test]
    fn landings_are_named_by_a_word() {
        for yes in [
            "Lifts",
            "Level 2 Lift Lobby",
            "STAIRS",
            "stairs b",
            "Escalators",
        ] {
            assert!(names_landing(yes), "{yes}");
        }
        for no in ["Liftshaft Cafe", "Upstairs Bar", "Gift Shop", ""] {
            assert!(!names_landing(no), "{no}");
        }
    }
}
