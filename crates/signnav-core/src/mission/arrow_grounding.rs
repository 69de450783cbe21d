//! Which corridor a board's arrow means at the junction the robot stands at: the ground
//! step of sign following. A board prints each arrow to the nearest of eight directions,
//! so an arrow stands for a 45-degree sector, not a bearing; a board hung at an angle to
//! the corridors, or two corridors leaving close together, put the corridor meant
//! anywhere in that sector. Every board of the junction that names the same target is a
//! second look at it (each faces another approach and draws its own nearest
//! direction), so the corridor chosen is the one that lies outside the fewest of their
//! sectors by the least, then the nearest to all their arrows; it must lie within
//! [`super::local_rules::CUE_CORRIDOR_DEG`] of the newest board's arrow. A left, right
//! or straight arrow means a corridor of this level: a lift or stairs whose ride happens
//! to start at that bearing is never chosen for it.
//!
//! Bearings are the robot's odometry frame throughout (a board's arrows are turned into
//! it from the board's facing when it is read), so where the board hangs (before the
//! junction, past it, read on the way in) does not matter once the robot is back at the
//! junction.

use crate::geometry::bearing_difference_deg;

/// Half the sector an arrow stands for: a board's arrow is drawn to the nearest of eight
/// directions.
const ARROW_HALF_SECTOR_DEG: f64 = 22.5;

/// A way out of the junction as the grounding sees it: the caller's index for it, its
/// bearing (odometry frame) where the robot saw one, and the levels it changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct WayOut {
    pub index: usize,
    pub bearing_deg: Option<f64>,
    pub level_change: i64,
}

/// The way `boards_deg` mean: `boards_deg[0]` is the newest board's arrows for the
/// target (bearings, odometry frame), the rest the other boards of this junction naming
/// it. `None` where no way of this level lies within `max_off_deg` of the newest board's
/// arrows. Ties go to the lower index.
pub(super) fn ground(ways: &[WayOut], boards_deg: &[&[f64]], max_off_deg: f64) -> Option<usize> {
    let newest = boards_deg.first()?;
    // A way with no bearing seen is taken as a right angle off any arrow.
    let off = |w: &WayOut, bearings: &[f64]| {
        bearings
            .iter()
            .map(|&x| w.bearing_deg.map_or(90.0, |b| bearing_difference_deg(b, x)))
            .fold(f64::INFINITY, f64::min)
    };
    // How far a way lies outside the sector each board's arrow stands for, summed, then
    // how far from the arrows.
    let disagreement = |w: &WayOut| {
        boards_deg.iter().fold((0.0, 0.0), |(outside, total), b| {
            let d = off(w, b);
            (outside + (d - ARROW_HALF_SECTOR_DEG).max(0.0), total + d)
        })
    };
    ways.iter()
        .filter(|w| w.level_change == 0)
        .min_by(|a, b| {
            let (da, db) = (disagreement(a), disagreement(b));
            da.0.total_cmp(&db.0)
                .then(da.1.total_cmp(&db.1))
                .then(a.index.cmp(&b.index))
        })
        .filter(|w| off(w, newest) <= max_off_deg)
        .map(|w| w.index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::{Direction, Directions};

    const MAX_OFF_DEG: f64 = super::super::local_rules::CUE_CORRIDOR_DEG;

    fn ways(bearings_deg: &[f64]) -> Vec<WayOut> {
        bearings_deg
            .iter()
            .enumerate()
            .map(|(index, &b)| WayOut {
                index,
                bearing_deg: Some(b),
                level_change: 0,
            })
            .collect()
    }

    /// A board's arrow in the odometry frame, as the robot turns it when it reads it:
    /// the board faces `facing_deg` (its front's normal).
    fn arrow(dir: Direction, facing_deg: f64) -> Vec<f64> {
        Directions::one(dir).world_bearings_deg(facing_deg)
    }

    /// A board hung 30 degrees off the corridors (its "left" drawn where no corridor
    /// is): the arrow means the corridor of its sector's side it is nearest, not the one
    /// straight across the junction.
    #[test]
    fn an_oblique_boards_arrow_means_the_corridor_nearest_it() {
        let cross = ways(&[0.0, 90.0, 180.0, 270.0]);
        // Facing back along the robot's way in, turned 30 degrees: "left" lies at 120.
        let left = arrow(Direction::Left, 180.0 + 30.0);
        assert!((left[0] - 120.0).abs() < 1e-9, "{left:?}");
        assert_eq!(ground(&cross, &[&left], MAX_OFF_DEG), Some(1));
        // "Straight" on the same board lies at 30: the way ahead, not the one at 90.
        let straight = arrow(Direction::Straight, 180.0 + 30.0);
        assert_eq!(ground(&cross, &[&straight], MAX_OFF_DEG), Some(0));
        // An arrow 75 degrees from every way means none of them.
        assert_eq!(ground(&ways(&[0.0, 150.0]), &[&[75.0]], MAX_OFF_DEG), None);
    }

    /// A board past the junction (hung on the way out, facing the walker coming in) and
    /// one before it say the same in the odometry frame: straight on is the way ahead,
    /// back the way in, wherever the board hangs.
    #[test]
    fn a_board_past_the_junction_points_as_one_before_it() {
        let t = ways(&[0.0, 90.0, 180.0]);
        // The walker heads along 0; a board facing them faces 180, before or past.
        assert_eq!(
            ground(&t, &[&arrow(Direction::Straight, 180.0)], MAX_OFF_DEG),
            Some(0)
        );
        assert_eq!(
            ground(&t, &[&arrow(Direction::Back, 180.0)], MAX_OFF_DEG),
            Some(2)
        );
        assert_eq!(
            ground(&t, &[&arrow(Direction::Left, 180.0)], MAX_OFF_DEG),
            Some(1)
        );
    }

    /// Two corridors 42 degrees apart, both drawn "left" (90) by a board facing the way
    /// in: alone it means the nearer (70); a second board of the junction, facing another
    /// approach (turned 20 degrees) and drawing 110 for the same target, picks the other
    /// (112), which lies inside both sectors.
    #[test]
    fn the_boards_of_one_junction_tell_two_close_corridors_apart() {
        let close = ways(&[0.0, 70.0, 112.0, 180.0]);
        let first = arrow(Direction::Left, 180.0);
        assert_eq!(ground(&close, &[&first], MAX_OFF_DEG), Some(1));
        let second = arrow(Direction::Left, 200.0);
        assert!((second[0] - 110.0).abs() < 1e-9, "{second:?}");
        assert_eq!(ground(&close, &[&second, &first], MAX_OFF_DEG), Some(2));
        assert_eq!(ground(&close, &[&first, &second], MAX_OFF_DEG), Some(2));
    }

    /// A lift whose ride starts at the arrow's bearing is not the corridor a left arrow
    /// means; a way whose bearing was not seen counts as a right angle off.
    #[test]
    fn a_level_arrow_is_never_a_lift_and_an_unseen_bearing_is_far() {
        let mut lobby = ways(&[0.0, 90.0, 100.0]);
        lobby[1].level_change = 1;
        assert_eq!(ground(&lobby, &[&[90.0]], MAX_OFF_DEG), Some(2));
        let unseen = vec![
            WayOut {
                index: 0,
                bearing_deg: None,
                level_change: 0,
            },
            WayOut {
                index: 1,
                bearing_deg: Some(140.0),
                level_change: 0,
            },
        ];
        assert_eq!(ground(&unseen, &[&[90.0]], MAX_OFF_DEG), Some(1));
    }
}
