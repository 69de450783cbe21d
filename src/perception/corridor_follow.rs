//! Following a corridor with a laser scan until the next junction: how a robot with no
//! floor plan carries out "take the opening at bearing b".
//!
//! The robot drives along the opening's bearing from where it left the junction (the
//! corridor's line, odometry frame), each goal a few metres ahead and centred between
//! the walls seen left and right. It has reached a junction when
//! - a wall stands ahead within `stop_wall_m` (a dead end, or a corner where the corridor
//!   turns);
//! - a side way's mouth (from [`read_scan`]) lies abeam: its midpoint, projected on the
//!   corridor's line, is within `abeam_m` ahead (or just passed). A side way seen further
//!   ahead makes the next goal its abeam point, so the robot stops where the corridors
//!   cross rather than where it first glimpsed the side way;
//! - it has come as far as the core expected the next junction to be (`expect_m`, from
//!   the belief: a door on the corridor's own line shows nothing in a scan);
//! - or it has come `max_m` with nothing (it stops and looks).
//!
//! Side ways of the junction just left are behind the robot and ignored, and nothing
//! counts before `leave_m` (the robot is still in the junction it left).

use super::scan::{read_scan, Scan, ScanSettings};
use crate::geometry::{wrap_deg, Pose2};
use serde::{Deserialize, Serialize};

/// The robot has come as far as expected when within this of the point: more than a
/// controller's goal tolerance (signnav's servo stops within 8 cm), or a robot parked
/// short of its last goal would wait there forever.
pub const EXPECTED_SLACK_M: f64 = 0.3;
/// With an expected length, side ways count from this far before it (odometry drifts a
/// few per cent over a corridor).
pub const SIDE_WAYS_BEFORE_EXPECTED_M: f64 = 0.75;

#[derive(Clone, Debug, PartialEq)]
pub struct CorridorFollowSettings {
    /// Nothing counts as the next junction before this far along.
    pub leave_m: f64,
    /// A wall this close straight ahead ends the corridor.
    pub stop_wall_m: f64,
    /// A side way's mouth this close ahead (or up to `passed_m` behind) is abeam.
    pub abeam_m: f64,
    pub passed_m: f64,
    /// A way this far off the corridor's bearing (either side) is a side way.
    pub side_min_deg: f64,
    pub side_max_deg: f64,
    /// Side-way mouths farther ahead or farther off the line than this are ignored.
    pub side_ahead_max_m: f64,
    pub side_off_line_max_m: f64,
    /// Each goal is this far ahead along the corridor.
    pub lookahead_m: f64,
    /// Walls both closer than this to the sides centre the goal between them.
    pub centre_within_m: f64,
    /// Without an expected length, the robot stops and looks after this far.
    pub max_m: f64,
    pub scan: ScanSettings,
}

impl Default for CorridorFollowSettings {
    fn default() -> Self {
        CorridorFollowSettings {
            leave_m: 1.0,
            stop_wall_m: 1.15,
            abeam_m: 0.25,
            passed_m: 1.0,
            side_min_deg: 50.0,
            side_max_deg: 130.0,
            side_ahead_max_m: 6.0,
            side_off_line_max_m: 3.5,
            lookahead_m: 3.0,
            centre_within_m: 2.5,
            max_m: 40.0,
            scan: ScanSettings::default(),
        }
    }
}

/// Why the robot stopped where it did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JunctionCue {
    WallAhead,
    SideWay,
    Expected,
    MaxLength,
}

/// What to do after a scan.
#[derive(Clone, Debug, PartialEq)]
pub enum FollowStep {
    /// Drive on to this odometry-frame point (a few metres ahead, or a side way's abeam
    /// point).
    Drive { goal_m: [f64; 2], approaching: bool },
    /// At the next junction: stop here.
    Arrived { cue: JunctionCue, along_m: f64 },
}

/// One corridor being followed: from `origin_m` (odometry frame) along `bearing_deg`.
#[derive(Clone, Debug, PartialEq)]
pub struct CorridorFollow {
    pub bearing_deg: f64,
    pub origin_m: [f64; 2],
    /// How far along the core expects the next junction, metres.
    pub expect_m: Option<f64>,
    pub settings: CorridorFollowSettings,
}

impl CorridorFollow {
    pub fn new(bearing_deg: f64, origin_m: [f64; 2], expect_m: Option<f64>) -> Self {
        CorridorFollow {
            bearing_deg,
            origin_m,
            expect_m: expect_m.filter(|e| e.is_finite() && *e > 0.0),
            settings: CorridorFollowSettings::default(),
        }
    }

    fn direction(&self) -> [f64; 2] {
        let b = self.bearing_deg.to_radians();
        [b.cos(), b.sin()]
    }

    /// Distance along the corridor's line and to its left, of an odometry-frame point.
    pub fn line_coordinates(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let [dx, dy] = self.direction();
        let (px, py) = (x_m - self.origin_m[0], y_m - self.origin_m[1]);
        (px * dx + py * dy, -px * dy + py * dx)
    }

    /// The odometry-frame point `along_m` along the line and `left_m` to its left.
    pub fn point(&self, along_m: f64, left_m: f64) -> [f64; 2] {
        let [dx, dy] = self.direction();
        [
            self.origin_m[0] + along_m * dx - left_m * dy,
            self.origin_m[1] + along_m * dy + left_m * dx,
        ]
    }

    /// Side ways count from here on: with an expected length, only near it. Side ways
    /// before it are doors and recesses the floor plan does not draw, or the mouth of a
    /// way that leaves the junction at a shallow angle: that mouth opens a metre or two
    /// before the junction's centre, and a robot stopped there reads every way's bearing
    /// askew (from 2 m short of a crossing it took the north way for the west one).
    fn side_ways_from_m(&self) -> f64 {
        match self.expect_m {
            Some(e) => (e - SIDE_WAYS_BEFORE_EXPECTED_M).max(self.settings.leave_m),
            None => self.settings.leave_m,
        }
    }

    /// Decides from one scan taken at `pose` (odometry frame; the scan in the robot's
    /// frame, as `sensor_msgs/LaserScan` gives it).
    pub fn step(&self, pose: &Pose2, scan: &Scan<'_>) -> FollowStep {
        let s = &self.settings;
        let (along_m, left_now_m) = self.line_coordinates(pose.x_m, pose.y_m);
        let heading_deg = pose.heading_rad.to_degrees();
        // The corridor's bearing in the scan's frame.
        let ahead_rel_deg = wrap_deg(self.bearing_deg - heading_deg);
        let free = |rel_deg: f64, half_deg: f64| free_range(scan, rel_deg, half_deg);
        let mut approach: Option<f64> = None;
        if along_m >= s.leave_m && free(ahead_rel_deg, 2.0).is_some_and(|r| r <= s.stop_wall_m) {
            return FollowStep::Arrived {
                cue: JunctionCue::WallAhead,
                along_m,
            };
        }
        if along_m >= self.side_ways_from_m() {
            let reading = read_scan(scan, &s.scan);
            let (c, sn) = (pose.heading_rad.cos(), pose.heading_rad.sin());
            for way in &reading.openings {
                let off = crate::geometry::bearing_difference_deg(way.bearing_deg, ahead_rel_deg);
                if off < s.side_min_deg || off > s.side_max_deg {
                    continue;
                }
                let [mx, my] = way.mouth_m;
                let mouth = [pose.x_m + c * mx - sn * my, pose.y_m + sn * mx + c * my];
                let (mouth_along, mouth_left) = self.line_coordinates(mouth[0], mouth[1]);
                // The ways of the junction left behind open near where the robot left it.
                let of_the_last_junction = mouth_along < s.leave_m;
                let ahead = mouth_along - along_m;
                if of_the_last_junction
                    || (mouth_left - left_now_m).abs() > s.side_off_line_max_m
                    || ahead > s.side_ahead_max_m
                    || ahead < -s.passed_m
                {
                    continue;
                }
                if ahead <= s.abeam_m {
                    return FollowStep::Arrived {
                        cue: JunctionCue::SideWay,
                        along_m,
                    };
                }
                approach = Some(approach.map_or(mouth_along, |a: f64| a.min(mouth_along)));
            }
        }
        let stop_after = match self.expect_m {
            Some(e) => e,
            None => s.max_m,
        };
        if along_m >= stop_after - EXPECTED_SLACK_M {
            return FollowStep::Arrived {
                cue: if self.expect_m.is_some() {
                    JunctionCue::Expected
                } else {
                    JunctionCue::MaxLength
                },
                along_m,
            };
        }
        // Centre between the walls either side, when both are near (a corridor, not the
        // wedge where two corridors merge).
        let left_wall = free(wrap_deg(ahead_rel_deg + 90.0), 3.0);
        let right_wall = free(wrap_deg(ahead_rel_deg - 90.0), 3.0);
        let left_m = match (left_wall, right_wall) {
            (Some(l), Some(r))
                if along_m >= s.leave_m && l < s.centre_within_m && r < s.centre_within_m =>
            {
                left_now_m + ((l - r) / 2.0).clamp(-0.5, 0.5)
            }
            _ => left_now_m,
        };
        let (target_along, approaching) = match approach {
            Some(a) => (a.min(stop_after), true),
            None => ((along_m + s.lookahead_m).min(stop_after), false),
        };
        FollowStep::Drive {
            goal_m: self.point(target_along, left_m),
            approaching,
        }
    }
}

/// Rays this far either side of the corridor's bearing check a wall ahead for squareness...
const SQUARE_CHECK_DEG: f64 = 25.0;
/// ...which their ranges must match within this share of the longer one.
const SQUARE_TOLERANCE: f64 = 0.35;

impl CorridorFollow {
    /// Whether the wall ahead (from a scan at `pose`) stands square across the corridor,
    /// as a shut door does: the ranges 25 degrees either side of the corridor's bearing
    /// agree (and are short: a wall, not the corridor's sides far ahead), and the robot
    /// stands between two side walls, about centred. A robot that left its junction
    /// askew and meets the corridor's side or a corner sees one side much nearer.
    pub fn wall_square_across(&self, pose: &Pose2, scan: &Scan<'_>) -> bool {
        let ahead_rel_deg = wrap_deg(self.bearing_deg - pose.heading_rad.to_degrees());
        let at = |offset_deg: f64| free_range(scan, ahead_rel_deg + offset_deg, 2.0);
        let agree = |a: Option<f64>, b: Option<f64>, most_m: f64, tolerance: f64| match (a, b) {
            (Some(a), Some(b)) => a.max(b) <= most_m && (a - b).abs() <= tolerance,
            _ => false,
        };
        let (front_left, front_right) = (at(SQUARE_CHECK_DEG), at(-SQUARE_CHECK_DEG));
        let longer = front_left.unwrap_or(0.0).max(front_right.unwrap_or(0.0));
        agree(front_left, front_right, 2.0, SQUARE_TOLERANCE * longer)
            && agree(at(90.0), at(-90.0), 1.6, 0.5)
    }
}

/// The shortest valid range among the rays within `half_deg` of `rel_deg` (scan frame),
/// `None` when no ray there is valid.
fn free_range(scan: &Scan<'_>, rel_deg: f64, half_deg: f64) -> Option<f64> {
    let n = scan.ranges_m.len();
    if n == 0 || !scan.angle_increment_rad.is_finite() || scan.angle_increment_rad == 0.0 {
        return None;
    }
    (0..n)
        .filter(|&i| {
            crate::geometry::bearing_difference_deg(scan.angle(i).to_degrees(), rel_deg) <= half_deg
        })
        .map(|i| scan.range(i))
        .filter(|r| *r > 0.0)
        .min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::scan::{junction_walls, ray_cast_scan};

    fn pose(x: f64, y: f64, heading_deg: f64) -> Pose2 {
        Pose2 {
            x_m: x,
            y_m: y,
            heading_rad: heading_deg.to_radians(),
            level: 0,
        }
    }

    /// Drives a robot from `(0, 0)` along +x through `walls`, moving 0.13 m per scan
    /// towards each goal and parking within 8 cm of it (as the servo does), until it
    /// arrives; returns where it stopped and why.
    fn drive(walls: &[[[f64; 2]; 2]], expect_m: Option<f64>) -> (f64, f64, JunctionCue) {
        let follow = CorridorFollow::new(0.0, [0.0, 0.0], expect_m);
        let mut p = pose(0.0, 0.0, 0.0);
        for _ in 0..1000 {
            let ranges = ray_cast_scan(walls, p.x_m, p.y_m, p.heading_rad, 720, 12.0);
            let scan = Scan::all_round(&ranges, 12.0);
            match follow.step(&p, &scan) {
                FollowStep::Arrived { cue, .. } => return (p.x_m, p.y_m, cue),
                FollowStep::Drive { goal_m, .. } => {
                    let (dx, dy) = (goal_m[0] - p.x_m, goal_m[1] - p.y_m);
                    let d = dx.hypot(dy);
                    if d > 0.08 {
                        let step = d.min(0.13);
                        p.x_m += dx / d * step;
                        p.y_m += dy / d * step;
                    }
                }
            }
        }
        panic!("never arrived");
    }

    #[test]
    fn a_door_across_the_corridor_is_square_and_a_corner_met_askew_is_not() {
        let follow = CorridorFollow::new(0.0, [0.0, 0.0], None);
        let mut walls = vec![[[-3.0, 1.0], [20.0, 1.0]], [[-3.0, -1.0], [20.0, -1.0]]];
        walls.push([[3.5, -1.5], [3.5, 1.5]]);
        let p = pose(2.6, 0.0, 0.0);
        let ranges = ray_cast_scan(&walls, p.x_m, p.y_m, p.heading_rad, 720, 12.0);
        assert!(follow.wall_square_across(&p, &Scan::all_round(&ranges, 12.0)));
        // Off the line by most of the half-width, a wall slanting across ahead (the
        // corner a robot that left its junction askew runs into).
        let slanted = vec![
            [[-3.0, 1.0], [20.0, 1.0]],
            [[-3.0, -1.0], [20.0, -1.0]],
            [[2.0, -1.0], [4.5, 1.0]],
        ];
        let p = pose(2.6, 0.7, 0.0);
        let ranges = ray_cast_scan(&slanted, p.x_m, p.y_m, p.heading_rad, 720, 12.0);
        assert!(!follow.wall_square_across(&p, &Scan::all_round(&ranges, 12.0)));
        // Nothing ahead at all.
        let open = vec![[[-3.0, 1.0], [20.0, 1.0]], [[-3.0, -1.0], [20.0, -1.0]]];
        let p = pose(2.6, 0.0, 0.0);
        let ranges = ray_cast_scan(&open, p.x_m, p.y_m, p.heading_rad, 720, 12.0);
        assert!(!follow.wall_square_across(&p, &Scan::all_round(&ranges, 12.0)));
    }

    /// A corridor from the origin east to a junction at `(length, 0)` with ways at
    /// `bearings` (degrees) there, 2 m wide.
    fn corridor_to(length: f64, bearings: &[f64]) -> Vec<[[f64; 2]; 2]> {
        let mut walls = junction_walls(bearings, 2.0, 30.0);
        for w in walls.iter_mut() {
            for p in w.iter_mut() {
                p[0] += length;
            }
        }
        // The way back west runs to the start and a little past it.
        walls.retain(|w| !(w[0][0] < length - 0.5 && w[1][0] < length - 0.5));
        walls.push([[-3.0, 1.0], [length - 1.0, 1.0]]);
        walls.push([[-3.0, -1.0], [length - 1.0, -1.0]]);
        walls.push([[-3.0, -1.0], [-3.0, 1.0]]);
        walls
    }

    #[test]
    fn stops_abeam_of_a_t_junction_a_side_turn_and_at_a_dead_end() {
        for (bearings, cue) in [
            (vec![180.0, 90.0, -90.0], JunctionCue::SideWay),
            (vec![180.0, 0.0, 90.0], JunctionCue::SideWay),
            (vec![180.0, 0.0, 90.0, -90.0], JunctionCue::SideWay),
            (vec![180.0, 90.0], JunctionCue::SideWay),
            (vec![180.0], JunctionCue::WallAhead),
        ] {
            let (x, y, got) = drive(&corridor_to(12.0, &bearings), None);
            assert!(
                (x - 12.0).abs() <= 0.45 && y.abs() <= 0.3,
                "{bearings:?}: stopped at ({x:.2}, {y:.2}) by {got:?}"
            );
            // A corner is both a side way and (soon after) a wall: either stops it there.
            if bearings.len() > 2 || bearings.len() == 1 {
                assert_eq!(got, cue, "{bearings:?}");
            }
        }
    }

    #[test]
    fn a_straight_corridor_stops_where_the_core_expects_the_next_junction() {
        let walls = corridor_to(30.0, &[180.0, 90.0, -90.0]);
        // 9.04 m: the robot's 0.13 m steps park it 7 cm short of the last goal, inside
        // the servo's tolerance; it must still count as there (it waited forever).
        let (x, _, cue) = drive(&walls, Some(9.04));
        assert_eq!(cue, JunctionCue::Expected);
        assert!((x - 9.04).abs() <= EXPECTED_SLACK_M + 0.01, "{x}");
        // Without the expectation it goes on to the real junction.
        let (x, _, cue) = drive(&walls, None);
        assert_eq!(cue, JunctionCue::SideWay);
        assert!((x - 30.0).abs() <= 0.45, "{x}");
    }

    #[test]
    fn a_crossing_met_on_the_diagonal_is_reached_not_stopped_short_of() {
        // A diagonal corridor into a crossing (the campus stairs to its lift lobby): the
        // crossing's ways leave at 45 and 135 degrees either side, and their mouths open
        // along the arriving corridor's walls before the crossing's centre.
        let mut walls = junction_walls(&[180.0, 45.0, -45.0, 135.0, -135.0], 2.0, 30.0);
        for w in walls.iter_mut() {
            for p in w.iter_mut() {
                p[0] += 21.2;
            }
        }
        walls.push([[-3.0, -1.0], [-3.0, 1.0]]);
        let (x, y, _) = drive(&walls, Some(21.2));
        assert!(
            (x - 21.2).hypot(y) <= SIDE_WAYS_BEFORE_EXPECTED_M,
            "stopped at ({x:.2}, {y:.2}), the crossing is at (21.2, 0)"
        );
    }

    #[test]
    fn the_junction_left_behind_does_not_stop_the_robot() {
        // Start in the middle of a crossing: its side ways are abeam at the start.
        let mut walls = junction_walls(&[0.0, 90.0, 180.0, -90.0], 2.0, 20.0);
        walls.retain(|w| !(w[0][0] > 1.5 && w[1][0] > 1.5));
        walls.push([[1.0, 1.0], [15.0, 1.0]]);
        walls.push([[1.0, -1.0], [15.0, -1.0]]);
        walls.push([[15.0, -1.0], [15.0, 1.0]]);
        let (x, _, cue) = drive(&walls, None);
        assert_eq!(cue, JunctionCue::WallAhead);
        assert!((x - 14.0).abs() <= 0.3, "{x}");
    }

    #[test]
    fn an_off_centre_start_is_steered_back_to_the_corridor_line() {
        let walls = corridor_to(20.0, &[180.0, 90.0, -90.0]);
        let follow = CorridorFollow::new(0.0, [0.0, 0.6], None);
        let p = pose(2.0, 0.6, 0.0);
        let ranges = ray_cast_scan(&walls, p.x_m, p.y_m, p.heading_rad, 720, 12.0);
        match follow.step(&p, &Scan::all_round(&ranges, 12.0)) {
            FollowStep::Drive { goal_m, .. } => assert!(goal_m[1].abs() < 0.1, "{goal_m:?}"),
            other => panic!("{other:?}"),
        }
    }
}
