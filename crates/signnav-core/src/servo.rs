//! Servo geometry: the canonical viewpoint from which to read a sign, head-on along its
//! normal, as close as the camera allows while the whole board stays inside the image.

use crate::camera::CameraIntrinsics;
use crate::world::SignPlane;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Where to put the camera to read a sign.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Viewpoint {
    /// Camera position on the floor plane, map frame.
    pub x_m: f64,
    pub y_m: f64,
    /// Heading of the camera (looking at the board, against its normal).
    pub heading_rad: f64,
    /// Distance from the board's plane along its normal.
    pub standoff_m: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoOptions {
    /// Fraction of the image size kept clear on every side.
    pub margin_fraction: f64,
    /// Height of the camera's optical centre above the floor (it looks level).
    pub camera_height_m: f64,
    /// Never closer than this (bumpers, safety).
    pub min_standoff_m: f64,
}

impl Default for ServoOptions {
    fn default() -> Self {
        ServoOptions {
            margin_fraction: 0.05,
            camera_height_m: 1.2,
            min_standoff_m: 0.5,
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ServoError {
    #[error("sign normal is not horizontal enough to stand in front of (|n_xy| = {0:.3})")]
    NormalNotHorizontal(f64),
    #[error("sign plane has a non-finite or non-positive size")]
    BadPlane,
    #[error("margin {0} leaves no room in the image")]
    BadMargin(f64),
}

/// The minimal standoff along the normal at which every corner of the board projects
/// inside the image with the margin: the board is then as large as it can be.
pub fn canonical_viewpoint(
    plane: &SignPlane,
    intrinsics: &CameraIntrinsics,
    options: &ServoOptions,
) -> Result<Viewpoint, ServoError> {
    let n = Vector3::new(plane.normal[0], plane.normal[1], 0.0);
    let n_xy = n.norm();
    if !n_xy.is_finite() || n_xy < 0.2 {
        return Err(ServoError::NormalNotHorizontal(n_xy));
    }
    if !(plane.width_m.is_finite()
        && plane.height_m.is_finite()
        && plane.width_m > 0.0
        && plane.height_m > 0.0)
        || plane.centroid_m.iter().any(|c| !c.is_finite())
    {
        return Err(ServoError::BadPlane);
    }
    let m = options.margin_fraction;
    if !(0.0..0.45).contains(&m) {
        return Err(ServoError::BadMargin(m));
    }
    let n = n / n_xy;
    let (w, h) = (intrinsics.width_px as f64, intrinsics.height_px as f64);
    let (u_min, u_max) = (m * w, (1.0 - m) * w);
    let (v_min, v_max) = (m * h, (1.0 - m) * h);
    // Camera frame looking along -n: x right, y down; corner offsets in that frame.
    let dz = plane.centroid_m[2] - options.camera_height_m;
    let mut standoff = options.min_standoff_m;
    for (a, b) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        let x = a * plane.width_m / 2.0;
        let y = -(dz + b * plane.height_m / 2.0);
        // u = fx x / d + cx must lie in [u_min, u_max]: each side bounds d from below.
        for (offset, f, c, lo, hi) in [
            (x, intrinsics.fx_px, intrinsics.cx_px, u_min, u_max),
            (y, intrinsics.fy_px, intrinsics.cy_px, v_min, v_max),
        ] {
            if offset > 0.0 {
                standoff = standoff.max(f * offset / (hi - c).max(1e-9));
            } else if offset < 0.0 {
                standoff = standoff.max(f * offset / (lo - c).min(-1e-9));
            }
        }
    }
    Ok(Viewpoint {
        x_m: plane.centroid_m[0] + n.x * standoff,
        y_m: plane.centroid_m[1] + n.y * standoff,
        heading_rad: (-n.y).atan2(-n.x),
        standoff_m: standoff,
    })
}

/// Projects the board's corners from a viewpoint: for checks and for rendering.
pub fn project_board(
    plane: &SignPlane,
    viewpoint: &Viewpoint,
    intrinsics: &CameraIntrinsics,
    camera_height_m: f64,
) -> Vec<Option<nalgebra::Point2<f64>>> {
    let n = Vector3::new(plane.normal[0], plane.normal[1], 0.0).normalize();
    let right_of_board = Vector3::new(-n.y, n.x, 0.0); // seen from the front, board's right is camera's right
    let (c, s) = (viewpoint.heading_rad.cos(), viewpoint.heading_rad.sin());
    let camera = Point3::new(viewpoint.x_m, viewpoint.y_m, camera_height_m);
    [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .map(|(a, b)| {
            let corner = Point3::from(plane.centroid_m)
                + right_of_board * (-a * plane.width_m / 2.0)
                + Vector3::z() * (b * plane.height_m / 2.0);
            let d: Vector3<f64> = corner - camera;
            // map -> camera: forward = heading, right = heading - 90 deg, down = -z
            let p = Point3::new(d.x * s - d.y * c, -d.z, d.x * c + d.y * s);
            intrinsics.project(&p)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(width_m: f64, height_m: f64, facing_deg: f64, centre_height_m: f64) -> SignPlane {
        let f = facing_deg.to_radians();
        SignPlane {
            centroid_m: [3.0, -2.0, centre_height_m],
            normal: [f.cos(), f.sin(), 0.0],
            width_m,
            height_m,
        }
    }

    fn check_tight(p: &SignPlane, k: &CameraIntrinsics, o: &ServoOptions) {
        let vp = canonical_viewpoint(p, k, o).unwrap();
        let corners = project_board(p, &vp, k, o.camera_height_m);
        let (w, h) = (k.width_px as f64, k.height_px as f64);
        let m = o.margin_fraction;
        let mut slack = f64::INFINITY;
        for c in corners {
            let c = c.expect("corner in front of the camera");
            let s = [
                c.x - m * w,
                (1.0 - m) * w - c.x,
                c.y - m * h,
                (1.0 - m) * h - c.y,
            ];
            for v in s {
                assert!(v >= -1e-6, "corner {c:?} outside the margin");
                slack = slack.min(v);
            }
        }
        if vp.standoff_m > o.min_standoff_m + 1e-9 {
            assert!(
                slack.abs() < 1e-6,
                "board is not as large as it could be (slack {slack})"
            );
        }
        // On the normal, facing the board.
        let f = (p.normal[1]).atan2(p.normal[0]);
        assert!(crate::geometry::wrap_rad(vp.heading_rad - f - std::f64::consts::PI).abs() < 1e-9);
        let along =
            (vp.x_m - p.centroid_m[0]) * p.normal[0] + (vp.y_m - p.centroid_m[1]) * p.normal[1];
        assert!((along - vp.standoff_m).abs() < 1e-9);
    }

    #[test]
    fn viewpoint_is_tight_for_several_sizes_and_intrinsics() {
        let intrinsics = [
            CameraIntrinsics::default(),
            CameraIntrinsics::from_hfov(1280, 720, 70.0),
            CameraIntrinsics {
                cx_px: 300.0,
                cy_px: 260.0,
                ..CameraIntrinsics::from_hfov(640, 480, 60.0)
            },
        ];
        for k in intrinsics {
            for (w, h, facing, z) in [
                (1.2, 0.6, 0.0, 2.2),
                (3.0, 0.4, 135.0, 2.6),
                (0.5, 0.5, -60.0, 1.2),
                (1.9, 0.23, 90.0, 1.5),
            ] {
                check_tight(&plane(w, h, facing, z), &k, &ServoOptions::default());
            }
        }
    }

    #[test]
    fn wider_boards_need_more_distance() {
        let k = CameraIntrinsics::default();
        let o = ServoOptions {
            camera_height_m: 2.2,
            ..Default::default()
        };
        let near = canonical_viewpoint(&plane(1.0, 0.3, 0.0, 2.2), &k, &o).unwrap();
        let far = canonical_viewpoint(&plane(3.0, 0.3, 0.0, 2.2), &k, &o).unwrap();
        // Width-bound at the camera's height: d = fx (w/2) / (0.45 W).
        assert!((far.standoff_m - 320.0 * 1.5 / 288.0).abs() < 1e-9);
        assert!(far.standoff_m > 2.9 * near.standoff_m);
    }

    #[test]
    fn degenerate_planes_are_errors_not_panics() {
        let k = CameraIntrinsics::default();
        let mut p = plane(1.0, 1.0, 0.0, 2.0);
        p.normal = [0.0, 0.0, 1.0];
        assert!(matches!(
            canonical_viewpoint(&p, &k, &ServoOptions::default()),
            Err(ServoError::NormalNotHorizontal(_))
        ));
        let mut p = plane(1.0, 1.0, 0.0, 2.0);
        p.width_m = f64::NAN;
        assert_eq!(
            canonical_viewpoint(&p, &k, &ServoOptions::default()),
            Err(ServoError::BadPlane)
        );
    }
}
