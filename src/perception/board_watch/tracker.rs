//! The board tracker: stable ids of the robot's own for the boards it sees, from where
//! each hangs (odometry frame) and which way it faces, never a floor plan's.

use crate::world::SignPlane;

/// A one-line board whose plane lies this close (odometry frame, across the floor) to a
/// door plate already seen is that plate, seen cut by the frame's edge or from too far:
/// it is not tracked as a board, so the core never turns aside to read a plate.
pub const SAME_PLATE_M: f64 = 1.0;

/// Tracks kept at most: a long mission in a building full of boards stays bounded.
const MAX_TRACKS: usize = 4096;

/// A board the tracker follows, in the odometry frame.
#[derive(Clone, Debug, PartialEq)]
struct Track {
    id: i64,
    centroid_m: [f64; 3],
    normal: [f64; 3],
    observations: u32,
    /// The most legible text lines it was seen with (a door plate has one).
    most_lines: usize,
}

/// Gives boards stable ids from where they are (odometry frame) and which way they
/// face: a plane within 1 m of a tracked board, facing within 60 degrees, is that board;
/// anything else is a new board with the next id. Ids are the robot's own, never a
/// floor plan's.
#[derive(Clone, Debug, Default)]
pub struct BoardTracker {
    tracks: Vec<Track>,
    next_id: i64,
}

impl BoardTracker {
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// Notes that board `id` was seen with `lines` legible text lines.
    pub fn saw_lines(&mut self, id: i64, lines: usize) {
        if let Some(t) = self.tracks.iter_mut().find(|t| t.id == id) {
            t.most_lines = t.most_lines.max(lines);
        }
    }

    /// The most legible lines board `id` was ever seen with.
    pub fn most_lines(&self, id: i64) -> usize {
        self.tracks
            .iter()
            .find(|t| t.id == id)
            .map_or(0, |t| t.most_lines)
    }

    /// Whether a board seen with two or more legible lines is tracked within
    /// [`SAME_PLATE_M`] of `plane`, facing its way: a one-line board there is one of that
    /// board's lines (the others were not legible in this frame), not a door plate.
    pub fn multiline_board_near(&self, plane: &SignPlane) -> bool {
        let c = plane.centroid_m;
        self.tracks.iter().any(|t| {
            let d = (t.centroid_m[0] - c[0]).hypot(t.centroid_m[1] - c[1]);
            let facing = t.normal[0] * plane.normal[0] + t.normal[1] * plane.normal[1];
            t.most_lines >= 2 && d <= SAME_PLATE_M && facing >= 0.5
        })
    }

    /// Where board `id` is (running mean of its planes, odometry frame).
    pub fn centroid(&self, id: i64) -> Option<[f64; 3]> {
        self.tracks
            .iter()
            .find(|t| t.id == id)
            .map(|t| t.centroid_m)
    }

    /// Which way board `id` faces (its first plane's normal, odometry frame).
    pub fn normal(&self, id: i64) -> Option<[f64; 3]> {
        self.tracks.iter().find(|t| t.id == id).map(|t| t.normal)
    }

    /// The id of the tracked board `plane` belongs to (a new track when none is close).
    pub fn track(&mut self, plane: &SignPlane) -> i64 {
        let c = plane.centroid_m;
        let close = self.tracks.iter_mut().find(|t| {
            let d = ((t.centroid_m[0] - c[0]).powi(2) + (t.centroid_m[1] - c[1]).powi(2)).sqrt();
            let facing = t.normal[0] * plane.normal[0] + t.normal[1] * plane.normal[1];
            d <= 1.0 && facing >= 0.5
        });
        if let Some(t) = close {
            // A running mean: later, closer views refine the position.
            t.observations = t.observations.saturating_add(1);
            let w = 1.0 / f64::from(t.observations);
            for (mean, new) in t.centroid_m.iter_mut().zip(c) {
                *mean += w * (new - *mean);
            }
            return t.id;
        }
        self.next_id += 1;
        if self.tracks.len() >= MAX_TRACKS {
            self.tracks.remove(0);
        }
        self.tracks.push(Track {
            id: self.next_id,
            centroid_m: c,
            normal: plane.normal,
            observations: 1,
            most_lines: 0,
        });
        self.next_id
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(x: f64, y: f64, facing_deg: f64) -> SignPlane {
        let f = facing_deg.to_radians();
        SignPlane {
            centroid_m: [x, y, 2.2],
            normal: [f.cos(), f.sin(), 0.0],
            width_m: 1.2,
            height_m: 0.6,
        }
    }

    #[test]
    fn a_one_line_board_where_a_many_line_board_hangs_is_a_line_of_it() {
        let mut t = BoardTracker::default();
        let a = t.track(&plane(5.0, 0.0, 180.0));
        // Seen only with one legible line so far: it could still be a plate.
        t.saw_lines(a, 1);
        assert!(!t.multiline_board_near(&plane(5.2, 0.1, 180.0)));
        t.saw_lines(a, 3);
        assert_eq!(t.most_lines(a), 3);
        assert!(t.multiline_board_near(&plane(5.2, 0.1, 180.0)));
        // Facing the other way, or 2 m off: another thing.
        assert!(!t.multiline_board_near(&plane(5.2, 0.1, 0.0)));
        assert!(!t.multiline_board_near(&plane(7.0, 0.0, 180.0)));
    }

    #[test]
    fn the_tracker_keeps_an_id_per_board_and_tells_back_to_back_boards_apart() {
        let mut t = BoardTracker::default();
        let a = t.track(&plane(5.0, 0.0, 180.0));
        // The same board seen again from nearer, with a plane fit 40 cm off.
        assert_eq!(t.track(&plane(5.3, 0.2, 170.0)), a);
        // A board back to back with it (facing the other way) is another board.
        let b = t.track(&plane(5.0, 0.1, 0.0));
        assert_ne!(a, b);
        // One 3 m away is another board too.
        let c = t.track(&plane(8.0, 0.0, 180.0));
        assert!(c != a && c != b);
        assert_eq!(t.len(), 3);
        assert!(a >= 1, "ids are the robot's own, from 1");
    }
}
