//! Planar geometry in the map frame: x east, y north, angles counter-clockwise from +x.

use serde::{Deserialize, Serialize};

/// A robot pose in the map frame (`map_from_robot`), with its floor level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
    pub level: i64,
}

impl Pose2 {
    pub fn distance_to(&self, x_m: f64, y_m: f64) -> f64 {
        (self.x_m - x_m).hypot(self.y_m - y_m)
    }
}

/// A planar rigid transform `[x_m, y_m, yaw_rad]`: where a child frame's origin and x
/// axis sit in its parent (`map_from_odom`, for example).
pub type Transform2 = [f64; 3];

/// `[x, y, yaw]` in the child frame -> the same pose in the parent frame.
pub fn to_parent_frame(parent_from_child: &Transform2, child: [f64; 3]) -> [f64; 3] {
    let [tx, ty, yaw] = *parent_from_child;
    let (c, s) = (yaw.cos(), yaw.sin());
    [
        tx + c * child[0] - s * child[1],
        ty + s * child[0] + c * child[1],
        wrap_rad(child[2] + yaw),
    ]
}

/// `[x, y, yaw]` in the parent frame -> the same pose in the child frame.
pub fn to_child_frame(parent_from_child: &Transform2, parent: [f64; 3]) -> [f64; 3] {
    let [tx, ty, yaw] = *parent_from_child;
    let (dx, dy) = (parent[0] - tx, parent[1] - ty);
    let (c, s) = (yaw.cos(), yaw.sin());
    [c * dx + s * dy, -s * dx + c * dy, wrap_rad(parent[2] - yaw)]
}

/// The `parent_from_child` transform under which `child` (a pose in the child frame)
/// is `parent` (the same pose in the parent frame): how to re-anchor a frame that jumped,
/// such as an odometry frame restarted at zero.
pub fn frame_placing(parent: [f64; 3], child: [f64; 3]) -> Transform2 {
    let yaw = wrap_rad(parent[2] - child[2]);
    let (c, s) = (yaw.cos(), yaw.sin());
    [
        parent[0] - (c * child[0] - s * child[1]),
        parent[1] - (s * child[0] + c * child[1]),
        yaw,
    ]
}

/// Wraps an angle to (-180, 180] degrees.
pub fn wrap_deg(angle_deg: f64) -> f64 {
    let mut a = angle_deg % 360.0;
    if a <= -180.0 {
        a += 360.0;
    } else if a > 180.0 {
        a -= 360.0;
    }
    a
}

/// Wraps an angle to (-pi, pi] radians.
pub fn wrap_rad(angle_rad: f64) -> f64 {
    wrap_deg(angle_rad.to_degrees()).to_radians()
}

/// Absolute difference of two bearings in degrees, in [0, 180].
pub fn bearing_difference_deg(a_deg: f64, b_deg: f64) -> f64 {
    wrap_deg(a_deg - b_deg).abs()
}

/// Bearing of the vector from `(x0, y0)` to `(x1, y1)` in degrees.
pub fn bearing_deg(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    (y1 - y0).atan2(x1 - x0).to_degrees()
}

/// Whether the open segments p0-p1 and q0-q1 cross (touching endpoints do not count,
/// so a line of sight that grazes a wall's end is not blocked).
pub fn segments_cross(p0: [f64; 2], p1: [f64; 2], q0: [f64; 2], q1: [f64; 2]) -> bool {
    fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    }
    let d1 = orient(q0, q1, p0);
    let d2 = orient(q0, q1, p1);
    let d3 = orient(p0, p1, q0);
    let d4 = orient(p0, p1, q1);
    (d1 * d2 < 0.0) && (d3 * d4 < 0.0)
}

/// Length of a polyline.
pub fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The point at arc length `s_m` along a polyline and the bearing (rad) of its segment.
pub fn point_along(points: &[[f64; 2]], s_m: f64) -> ([f64; 2], f64) {
    let mut remaining = s_m.max(0.0);
    let mut last_bearing = 0.0;
    for w in points.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if len > 1e-9 {
            last_bearing = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
        }
        if remaining <= len {
            let t = if len > 1e-9 { remaining / len } else { 0.0 };
            return (
                [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ],
                last_bearing,
            );
        }
        remaining -= len;
    }
    (points.last().copied().unwrap_or([0.0, 0.0]), last_bearing)
}

/// Parameter t where the ray o + t d meets segment ab (t > 0), if it does.
pub fn ray_segment(ox: f64, oy: f64, d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let denom = d[0] * e[1] - d[1] * e[0];
    if denom.abs() < 1e-12 {
        return None;
    }
    let (ax, ay) = (a[0] - ox, a[1] - oy);
    let t = (ax * e[1] - ay * e[0]) / denom;
    let s = (ax * d[1] - ay * d[0]) / denom;
    (t > 1e-6 && (0.0..=1.0).contains(&s)).then_some(t)
}

#[cfg(test)]
mod tests {

    #[test]
    fn frame_transforms_invert_each_other() {
        let map_from_odom = [55.0, 60.0, 1.2];
        let odom = [2.0, -1.0, 0.4];
        let map = to_parent_frame(&map_from_odom, odom);
        let back = to_child_frame(&map_from_odom, map);
        for (a, b) in odom.iter().zip(back) {
            assert!((a - b).abs() < 1e-12, "{odom:?} {back:?}");
        }
        // The odom origin is the transform's position; its x axis points along its yaw.
        assert_eq!(to_parent_frame(&map_from_odom, [0.0; 3])[..2], [55.0, 60.0]);
        let ahead = to_parent_frame(&map_from_odom, [1.0, 0.0, 0.0]);
        assert!((ahead[0] - (55.0 + 1.2f64.cos())).abs() < 1e-12);
    }

    use super::*;

    #[test]
    fn wrapping() {
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(wrap_deg(540.0), 180.0);
        assert!((bearing_difference_deg(170.0, -170.0) - 20.0).abs() < 1e-9);
    }

    #[test]
    fn crossing() {
        assert!(segments_cross(
            [0.0, 0.0],
            [2.0, 2.0],
            [0.0, 2.0],
            [2.0, 0.0]
        ));
        assert!(!segments_cross(
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [1.0, 1.0]
        ));
        assert!(!segments_cross(
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, 1.0],
            [2.0, 0.0]
        ));
    }

    #[test]
    fn along() {
        let pts = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]];
        assert_eq!(polyline_length(&pts), 4.0);
        let (p, b) = point_along(&pts, 3.0);
        assert!((p[0] - 2.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9);
        assert!((b - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }
}
