//! Planar geometry: poses and transforms typed by their frame (`Pose<Map>`, `Pose<Odom>`,
//! `Transform<Map, Odom>` is `map_from_odom`), angles, segments and polylines. The map frame
//! has x east, y north, angles counter-clockwise from +x.

use serde::{Deserialize, Serialize};

/// A robot pose with its floor level, in the frame its name says (`pose` of the world
/// truth is in the map frame, `odometry` in the odometry frame, its level counting the
/// level changes made). For arithmetic between frames use [`Pose`] and [`Transform`].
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

/// The frames a planar pose or transform is in, as types: a `Pose<Map>` cannot be handed
/// where a `Pose<Odom>` is wanted, and `map_from_odom * pose_in_odom` is a `Pose<Map>`.
pub trait Frame: Copy + Clone + std::fmt::Debug + PartialEq {}

/// The floor plan's frame: metres, x east, y north, angles counter-clockwise from +x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Map;
impl Frame for Map {}

/// The odometry frame the core works in: where the robot started (or where its odometry
/// was re-anchored), drifting with the wheels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odom;
impl Frame for Odom {}

/// The robot's own frame (`base_link`): x ahead, y to its left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot;
impl Frame for Robot {}

/// A planar pose (position and heading) in frame `F`, on `nalgebra::Isometry2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<F: Frame> {
    isometry: nalgebra::Isometry2<f64>,
    frame: std::marker::PhantomData<F>,
}

impl<F: Frame> Pose<F> {
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Pose<F> {
        Pose {
            isometry: nalgebra::Isometry2::new(nalgebra::Vector2::new(x_m, y_m), heading_rad),
            frame: std::marker::PhantomData,
        }
    }

    /// A [`Pose2`]'s position and heading (its level is not part of a planar frame),
    /// declared to be in `F`.
    pub fn of(pose: &Pose2) -> Pose<F> {
        Pose::new(pose.x_m, pose.y_m, pose.heading_rad)
    }

    pub fn x_m(&self) -> f64 {
        self.isometry.translation.x
    }

    pub fn y_m(&self) -> f64 {
        self.isometry.translation.y
    }

    /// In (-pi, pi].
    pub fn heading_rad(&self) -> f64 {
        self.isometry.rotation.angle()
    }

    /// The transform from the frame `G` whose origin and x axis are this pose
    /// (`odom_from_robot` of the robot's pose in odom).
    pub fn as_origin_of<G: Frame>(&self) -> Transform<F, G> {
        Transform {
            isometry: self.isometry,
            frames: std::marker::PhantomData,
        }
    }

    /// As a [`Pose2`] on `level`.
    pub fn on_level(&self, level: i64) -> Pose2 {
        Pose2 {
            x_m: self.x_m(),
            y_m: self.y_m(),
            heading_rad: self.heading_rad(),
            level,
        }
    }
}

/// A planar rigid transform `To <- From` (`Transform<Map, Odom>` is `map_from_odom`):
/// where `From`'s origin and x axis sit in `To`. Applied to a pose or a point in `From`
/// with `*`, composed with `*` (`map_from_odom * odom_from_driver`), inverted to the other
/// way round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<To: Frame, From: Frame> {
    isometry: nalgebra::Isometry2<f64>,
    frames: std::marker::PhantomData<(To, From)>,
}

impl<To: Frame, From: Frame> Transform<To, From> {
    /// `From`'s origin at `(x_m, y_m)` of `To`, its x axis turned `yaw_rad` from `To`'s.
    pub fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Transform<To, From> {
        Transform {
            isometry: nalgebra::Isometry2::new(nalgebra::Vector2::new(x_m, y_m), yaw_rad),
            frames: std::marker::PhantomData,
        }
    }

    pub fn identity() -> Transform<To, From> {
        Transform::new(0.0, 0.0, 0.0)
    }

    /// The transform under which `from` (a pose in `From`) is `to` (the same pose in
    /// `To`): how to re-anchor a frame that jumped, such as an odometry restarted at zero,
    /// or where a drifting odometry frame sits by the robot's true pose.
    pub fn placing(to: Pose<To>, from: Pose<From>) -> Transform<To, From> {
        Transform {
            isometry: to.isometry * from.isometry.inverse(),
            frames: std::marker::PhantomData,
        }
    }

    pub fn inverse(&self) -> Transform<From, To> {
        Transform {
            isometry: self.isometry.inverse(),
            frames: std::marker::PhantomData,
        }
    }

    pub fn x_m(&self) -> f64 {
        self.isometry.translation.x
    }

    pub fn y_m(&self) -> f64 {
        self.isometry.translation.y
    }

    /// In (-pi, pi].
    pub fn yaw_rad(&self) -> f64 {
        self.isometry.rotation.angle()
    }

    /// A point of `From` in `To`.
    pub fn point(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let p = self.isometry * nalgebra::Point2::new(x_m, y_m);
        (p.x, p.y)
    }

    /// A direction of `From` (a vector, not turned by the translation) in `To`.
    pub fn direction(&self, x: f64, y: f64) -> (f64, f64) {
        let v = self.isometry.rotation * nalgebra::Vector2::new(x, y);
        (v.x, v.y)
    }
}

impl<To: Frame, From: Frame> std::ops::Mul<Pose<From>> for Transform<To, From> {
    type Output = Pose<To>;
    fn mul(self, pose: Pose<From>) -> Pose<To> {
        Pose {
            isometry: self.isometry * pose.isometry,
            frame: std::marker::PhantomData,
        }
    }
}

impl<To: Frame, Via: Frame, From: Frame> std::ops::Mul<Transform<Via, From>>
    for Transform<To, Via>
{
    type Output = Transform<To, From>;
    fn mul(self, inner: Transform<Via, From>) -> Transform<To, From> {
        Transform {
            isometry: self.isometry * inner.isometry,
            frames: std::marker::PhantomData,
        }
    }
}

/// Wraps an angle to (-180, 180] degrees.
///
/// Angles within a turn and a half take one exact subtraction (Sterbenz: `a - 360` is
/// exact for `a` in [180, 720]), the same bits as the remainder below: the belief wraps
/// millions of bearing differences an update, and the remainder is the slow part.
pub fn wrap_deg(angle_deg: f64) -> f64 {
    let a = angle_deg;
    if a > -180.0 && a <= 180.0 {
        return a;
    }
    if a > 180.0 && a <= 540.0 {
        return a - 360.0;
    }
    // (-360 % 360 is -0, which the sum would make +0.)
    if a > -540.0 && a <= -180.0 && a != -360.0 {
        return a + 360.0;
    }
    wrap_deg_by_remainder(a)
}

fn wrap_deg_by_remainder(angle_deg: f64) -> f64 {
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

    use super::*;

    #[test]
    fn frame_transforms_invert_and_compose() {
        let map_from_odom = Transform::<Map, Odom>::new(55.0, 60.0, 1.2);
        let odom = Pose::<Odom>::new(2.0, -1.0, 0.4);
        let map: Pose<Map> = map_from_odom * odom;
        let back: Pose<Odom> = map_from_odom.inverse() * map;
        assert!((back.x_m() - 2.0).abs() < 1e-12 && (back.y_m() + 1.0).abs() < 1e-12);
        assert!((back.heading_rad() - 0.4).abs() < 1e-12);
        // The odom origin is the transform's position; its x axis points along its yaw.
        let origin = map_from_odom * Pose::<Odom>::new(0.0, 0.0, 0.0);
        assert!((origin.x_m() - 55.0).abs() < 1e-12 && (origin.y_m() - 60.0).abs() < 1e-12);
        let (ax, ay) = map_from_odom.point(1.0, 0.0);
        assert!((ax - (55.0 + 1.2f64.cos())).abs() < 1e-12);
        assert!((ay - (60.0 + 1.2f64.sin())).abs() < 1e-12);
        // Headings wrap into (-pi, pi].
        let turned = Transform::<Map, Odom>::new(0.0, 0.0, 3.0) * Pose::<Odom>::new(0.0, 0.0, 3.0);
        assert!((turned.heading_rad() - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
        // Composing with the inverse is the identity.
        let id: Transform<Map, Map> = map_from_odom * map_from_odom.inverse();
        assert!(id.x_m().abs() < 1e-12 && id.y_m().abs() < 1e-12 && id.yaw_rad().abs() < 1e-12);
    }

    #[test]
    fn placing_puts_the_pose_where_it_is_seen() {
        let seen_in_map = Pose::<Map>::new(10.0, 4.0, -0.5);
        let odometry = Pose::<Odom>::new(3.0, 1.0, 0.25);
        let map_from_odom = Transform::placing(seen_in_map, odometry);
        let placed = map_from_odom * odometry;
        assert!((placed.x_m() - 10.0).abs() < 1e-12 && (placed.y_m() - 4.0).abs() < 1e-12);
        assert!((placed.heading_rad() + 0.5).abs() < 1e-12);
    }

    #[test]
    fn wrapping() {
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(wrap_deg(540.0), 180.0);
        assert!((bearing_difference_deg(170.0, -170.0) - 20.0).abs() < 1e-9);
    }

    proptest::proptest! {
        /// The quick path gives the remainder's bits, at the turn-and-a-half edges too.
        #[test]
        fn wrapping_quickly_is_wrapping_by_the_remainder(a in -2000.0f64..2000.0, edge in 0usize..9) {
            let edges = [-540.0, -360.0, -180.0, 0.0, 180.0, 360.0, 540.0, -540.0 - 1e-9, 540.0 + 1e-9];
            for x in [a, edges[edge], f64::from_bits(edges[edge].to_bits() + 1)] {
                let (quick, slow) = (wrap_deg(x), wrap_deg_by_remainder(x));
                proptest::prop_assert_eq!(quick.to_bits(), slow.to_bits(), "at {}", x);
            }
        }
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
