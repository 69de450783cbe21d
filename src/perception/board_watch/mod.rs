//! Which of the panels a camera detects are wayfinding boards to track and which are door
//! plates, and the memory of each: the board tracker (ids of the robot's own, from where
//! each board hangs in the odometry frame) and the plates seen, with where they hang and
//! when. The ROS world (`ros::robot_world`) and the simulator's rendered camera
//! (`sim::rendered`) both decide through this one part, so a plate is told from a board
//! the same way on a robot and in the simulator.
//!
//! A plate is a small one-line panel with no arrow, whole in the frame and standing
//! alone; a one-line panel where a many-line board hangs is a line of that board. Plates
//! are never tracked as boards, so the core never turns aside to read one; a robot reads
//! the plates it has seen within reach of where it stands.

mod tracker;

pub use tracker::{BoardTracker, SAME_PLATE_M};

use crate::perception::ocr::TextLine;
use crate::perception::plane::cut_by_frame;
use crate::world::SignPlane;

/// A panel at most this tall (plane fit), whole in the frame, with one line of text, no
/// arrow in it and no other legible line stacked on it, is a door plate: it names where
/// the robot is. (A wayfinding board cut by the frame's edge can show one line of its
/// panel, so cut boards are never plates.) This is the weak point of plate reading
/// today: the plane fit of a 0.45 x 0.2 m plate can come out 0.3-0.6 m tall, as large as
/// a small board, so such a plate is tracked as a board and its read finds one line.
pub const PLATE_MAX_HEIGHT_M: f64 = 0.35;
/// Plates seen longer ago than this (seconds) are forgotten.
pub const PLATE_MEMORY_S: f64 = 60.0;
/// Plates kept at most (the oldest go first).
const MAX_PLATES: usize = 256;

/// A door plate seen: its text as read, where it hangs (odometry frame) and when
/// (seconds on the caller's clock).
#[derive(Clone, Debug, PartialEq)]
struct PlateSeen {
    text: String,
    at_m: [f64; 2],
    seen_s: f64,
}

/// What the watch counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WatchCounts {
    /// Door plates seen for the first time where they hang.
    pub plates_seen: u64,
    /// One-line panels taken for a plate already seen there (not tracked as boards).
    pub plates_seen_again: u64,
}

/// One detected panel as a frame shows it.
#[derive(Clone, Copy, Debug)]
pub struct Panel<'a> {
    /// Its box in the frame, pixels `[x1, y1, x2, y2]`.
    pub bbox_px: [f32; 4],
    /// The frame's size, pixels.
    pub frame_px: (u32, u32),
    /// Its plane fit (odometry frame).
    pub plane: &'a SignPlane,
}

/// The board tracker and the door plates seen (see the module's text).
#[derive(Clone, Debug, Default)]
pub struct BoardWatch {
    tracker: BoardTracker,
    plates: Vec<PlateSeen>,
    counts: WatchCounts,
}

impl BoardWatch {
    pub fn tracker(&self) -> &BoardTracker {
        &self.tracker
    }

    pub fn counts(&self) -> WatchCounts {
        self.counts
    }

    /// Takes in one detected panel of a frame, with the frame's legible text lines
    /// (`legible`, every one the OCR read with confidence), at `now_s`: the id of the
    /// board it is, or `None` when it is a door plate (remembered where it hangs).
    pub fn observe(&mut self, panel: Panel<'_>, legible: &[&TextLine], now_s: f64) -> Option<i64> {
        let plane = panel.plane;
        let lines: Vec<&TextLine> = legible
            .iter()
            .copied()
            .filter(|l| inside(&l.bounds_px(), &panel.bbox_px))
            .collect();
        if let [line] = lines.as_slice() {
            if self.near_a_plate(&plane.centroid_m) {
                self.counts.plates_seen_again += 1;
                return None;
            }
            let (w, h) = panel.frame_px;
            let small = plane.height_m <= PLATE_MAX_HEIGHT_M;
            let no_arrow = !line.text.chars().any(is_arrow);
            let whole = cut_by_frame(panel.bbox_px, w, h) == (false, false);
            let alone = stands_alone(line, legible) && !self.tracker.multiline_board_near(plane);
            if small && no_arrow && whole && alone {
                self.remember_plate(&line.text, plane, now_s);
                return None;
            }
            tracing::debug!(
                "one-line board {:?} ({:.2} x {:.2} m) is no plate: small {small}, \
                 no arrow {no_arrow}, whole {whole}, alone {alone}",
                line.text,
                plane.width_m,
                plane.height_m
            );
        }
        let id = self.tracker.track(plane);
        self.tracker.saw_lines(id, lines.len());
        if lines.len() >= 2 {
            // Plates remembered where this board hangs were its lines.
            let c = plane.centroid_m;
            self.plates
                .retain(|p| (p.at_m[0] - c[0]).hypot(p.at_m[1] - c[1]) > SAME_PLATE_M);
        }
        // A board tracked where a door plate hangs, never seen with more than one
        // legible line, is that plate (first seen from afar, or cut by the frame).
        if self.is_a_plate(id) {
            self.counts.plates_seen_again += 1;
            return None;
        }
        Some(id)
    }

    /// Whether tracked board `id` is a door plate: never seen with more than one legible
    /// line, where a plate was seen.
    pub fn is_a_plate(&self, id: i64) -> bool {
        self.tracker.most_lines(id) <= 1
            && self
                .tracker
                .centroid(id)
                .is_some_and(|c| self.near_a_plate(&c))
    }

    /// Whether a door plate was seen within [`SAME_PLATE_M`] of `centroid_m`.
    pub fn near_a_plate(&self, centroid_m: &[f64; 3]) -> bool {
        self.plates
            .iter()
            .any(|p| (p.at_m[0] - centroid_m[0]).hypot(p.at_m[1] - centroid_m[1]) <= SAME_PLATE_M)
    }

    /// The text of the plates seen within `radius_m` of `here_m` (odometry frame) in the
    /// last [`PLATE_MEMORY_S`], sorted, each once.
    pub fn plates_near(&self, here_m: [f64; 2], radius_m: f64, now_s: f64) -> Vec<String> {
        let mut names: Vec<String> = self
            .plates
            .iter()
            .filter(|p| now_s - p.seen_s <= PLATE_MEMORY_S)
            .filter(|p| (p.at_m[0] - here_m[0]).hypot(p.at_m[1] - here_m[1]) <= radius_m)
            .map(|p| p.text.clone())
            .collect();
        names.sort();
        names.dedup();
        names
    }

    fn remember_plate(&mut self, text: &str, plane: &SignPlane, now_s: f64) {
        self.counts.plates_seen += 1;
        tracing::debug!(
            "door plate {text:?}: {:.2} x {:.2} m at ({:.2}, {:.2}, {:.2}) odom",
            plane.width_m,
            plane.height_m,
            plane.centroid_m[0],
            plane.centroid_m[1],
            plane.centroid_m[2]
        );
        self.plates.retain(|p| now_s - p.seen_s <= PLATE_MEMORY_S);
        if self.plates.len() >= MAX_PLATES {
            self.plates.remove(0);
        }
        self.plates.push(PlateSeen {
            text: text.trim().to_string(),
            at_m: [plane.centroid_m[0], plane.centroid_m[1]],
            seen_s: now_s,
        });
    }
}

/// Whether `line` has no other legible line stacked just above or below it (within
/// 1.5 line heights, overlapping it across): a door plate carries one line, while a line
/// of a sign board that the grouping cut out of its board has its neighbours there.
fn stands_alone(line: &TextLine, legible: &[&TextLine]) -> bool {
    let [x1, y1, x2, y2] = line.bounds_px();
    let h = (y2 - y1).max(1.0);
    !legible.iter().any(|other| {
        let [a1, b1, a2, b2] = other.bounds_px();
        if [a1, b1, a2, b2] == [x1, y1, x2, y2] {
            return false;
        }
        let overlaps_across = a1 < x2 && a2 > x1;
        let gap = if b1 >= y2 {
            b1 - y2
        } else if y1 >= b2 {
            y1 - b2
        } else {
            0.0
        };
        overlaps_across && gap < 1.5 * h
    })
}

/// Arrows as OCR reads them (the Unicode arrow blocks).
fn is_arrow(c: char) -> bool {
    matches!(c as u32, 0x2190..=0x21FF | 0x27A0..=0x27BF | 0x2B00..=0x2BFF)
}

/// Whether box `a`'s centre lies inside box `b` (`[x1, y1, x2, y2]`).
pub fn inside(a: &[f32; 4], b: &[f32; 4]) -> bool {
    let (cx, cy) = ((a[0] + a[2]) / 2.0, (a[1] + a[3]) / 2.0);
    cx >= b[0] && cx <= b[2] && cy >= b[1] && cy <= b[3]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(text: &str, x1: f32, y1: f32, x2: f32, y2: f32) -> TextLine {
        TextLine {
            quad_px: [[x1, y1], [x2, y1], [x2, y2], [x1, y2]],
            box_score: 0.9,
            text: text.into(),
            confidence: 0.95,
        }
    }

    fn plane(x: f64, y: f64, height_m: f64) -> SignPlane {
        SignPlane {
            centroid_m: [x, y, 1.6],
            normal: [-1.0, 0.0, 0.0],
            width_m: 0.8,
            height_m,
        }
    }

    fn panel(plane: &SignPlane, bbox_px: [f32; 4]) -> Panel<'_> {
        Panel {
            bbox_px,
            frame_px: (640, 480),
            plane,
        }
    }

    #[test]
    fn a_small_lone_line_is_a_plate_read_near_where_it_hangs_and_forgotten_later() {
        let mut watch = BoardWatch::default();
        let plate = plane(3.0, 1.0, 0.25);
        let text = line("Room 5", 300.0, 200.0, 360.0, 215.0);
        let id = watch.observe(panel(&plate, [290.0, 190.0, 370.0, 225.0]), &[&text], 10.0);
        assert_eq!(id, None, "a plate is never a board to track");
        assert_eq!(watch.counts().plates_seen, 1);
        assert_eq!(watch.plates_near([3.5, 0.5], 1.2, 11.0), vec!["Room 5"]);
        assert!(
            watch.plates_near([6.0, 0.0], 1.2, 11.0).is_empty(),
            "too far"
        );
        assert!(
            watch
                .plates_near([3.5, 0.5], 1.2, 10.0 + PLATE_MEMORY_S + 1.0)
                .is_empty(),
            "forgotten"
        );
        // Seen again from a little further: the same plate, still no board.
        let again = plane(3.3, 1.1, 0.5);
        assert_eq!(
            watch.observe(panel(&again, [300.0, 200.0, 340.0, 220.0]), &[&text], 12.0),
            None
        );
        assert_eq!(watch.counts().plates_seen_again, 1);
    }

    #[test]
    fn lines_of_a_board_arrows_tall_panels_and_cut_panels_are_boards() {
        let tall = plane(3.0, 1.0, 0.9);
        let arrow = plane(6.0, 1.0, 0.25);
        let cut = plane(9.0, 1.0, 0.25);
        let stacked = plane(12.0, 1.0, 0.25);
        let one = line("Room 5", 300.0, 200.0, 360.0, 215.0);
        let with_arrow = line("\u{2190} Wards", 300.0, 200.0, 360.0, 215.0);
        let below = line("Pharmacy", 300.0, 222.0, 360.0, 237.0);
        let mut watch = BoardWatch::default();
        let bbox = [290.0, 190.0, 370.0, 225.0];
        assert!(watch.observe(panel(&tall, bbox), &[&one], 0.0).is_some());
        assert!(watch
            .observe(panel(&arrow, bbox), &[&with_arrow], 0.0)
            .is_some());
        assert!(watch
            .observe(
                panel(&cut, [0.0, 190.0, 80.0, 225.0]),
                &[&line("Room 5", 5.0, 200.0, 60.0, 215.0)],
                0.0
            )
            .is_some());
        // A line with a neighbour stacked under it (outside the grown panel) is a board's.
        assert!(watch
            .observe(panel(&stacked, bbox), &[&one, &below], 0.0)
            .is_some());
        assert_eq!(watch.counts().plates_seen, 0);
    }

    #[test]
    fn a_board_seen_with_many_lines_where_a_plate_was_taken_is_a_board() {
        let mut watch = BoardWatch::default();
        let p = plane(3.0, 1.0, 0.25);
        let a = line("Wards", 300.0, 200.0, 360.0, 215.0);
        assert_eq!(
            watch.observe(panel(&p, [290.0, 190.0, 370.0, 225.0]), &[&a], 0.0),
            None
        );
        // Nearer, the same panel shows two lines: a board, and the plate is dropped.
        let b = line("Pharmacy", 300.0, 222.0, 360.0, 237.0);
        let big = plane(3.1, 1.0, 0.6);
        let id = watch.observe(panel(&big, [290.0, 190.0, 370.0, 245.0]), &[&a, &b], 1.0);
        assert!(id.is_some());
        assert!(watch.plates_near([3.0, 1.0], 1.2, 1.0).is_empty());
        assert!(!watch.is_a_plate(id.unwrap_or_default()));
    }

    #[test]
    fn a_plate_line_stands_alone_and_a_board_line_has_neighbours_or_an_arrow() {
        let plate = line("Tower B", 100.0, 50.0, 220.0, 70.0);
        // A board further down the corridor, off to the side: not stacked on the plate.
        let far_board = line("CAFE", 400.0, 90.0, 470.0, 100.0);
        assert!(stands_alone(&plate, &[&plate, &far_board]));
        // The next line of the same board, just below.
        let below = line("EMERGENCY", 110.0, 78.0, 230.0, 98.0);
        assert!(!stands_alone(&plate, &[&plate, &below]));
        assert!("\u{2192} CAFE".chars().any(is_arrow));
        assert!(!"Tower B".chars().any(is_arrow));
    }
}
