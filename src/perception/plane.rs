//! Fitting a sign's plane to its depth pixels: back-projection with the camera intrinsics,
//! RANSAC for outliers (seeded, so deterministic), then a least-squares refit on the
//! inliers (SVD of the centred points). Gives the centroid, the unit normal facing the
//! camera and the board's extent, i.e. the `SignPlane` the servo viewpoint needs.

use crate::camera::CameraIntrinsics;
use nalgebra::{Matrix3xX, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A depth image: 16-bit millimetres or 32-bit float metres, row-major.
#[derive(Clone, Debug)]
pub enum DepthImage {
    Millimetres {
        width: u32,
        height: u32,
        data: Vec<u16>,
    },
    Metres {
        width: u32,
        height: u32,
        data: Vec<f32>,
    },
}

impl DepthImage {
    pub fn size(&self) -> (u32, u32) {
        match self {
            DepthImage::Millimetres { width, height, .. }
            | DepthImage::Metres { width, height, .. } => (*width, *height),
        }
    }

    /// Depth in metres at a pixel; `None` where invalid (0, NaN, out of the image).
    pub fn depth_m(&self, u: u32, v: u32) -> Option<f64> {
        let (w, h) = self.size();
        if u >= w || v >= h {
            return None;
        }
        let i = (v as usize) * (w as usize) + u as usize;
        let d = match self {
            DepthImage::Millimetres { data, .. } => f64::from(*data.get(i)?) / 1000.0,
            DepthImage::Metres { data, .. } => f64::from(*data.get(i)?),
        };
        (d.is_finite() && d > 0.0).then_some(d)
    }
}

/// Camera-frame points (x right, y down, z forward) of the valid depth pixels in a box
/// `[x1, y1, x2, y2]` (pixels, clipped to the image), every `stride`-th pixel.
pub(crate) fn backproject_box(
    depth: &DepthImage,
    k: &CameraIntrinsics,
    bbox: [f64; 4],
    stride: u32,
) -> Vec<Point3<f64>> {
    let (w, h) = depth.size();
    let clip = |x: f64, max: u32| x.clamp(0.0, f64::from(max)) as u32;
    let (u0, v0, u1, v1) = (
        clip(bbox[0], w),
        clip(bbox[1], h),
        clip(bbox[2], w),
        clip(bbox[3], h),
    );
    let mut points = Vec::new();
    let step = stride.max(1) as usize;
    for v in (v0..v1).step_by(step) {
        for u in (u0..u1).step_by(step) {
            if let Some(z) = depth.depth_m(u, v) {
                let x = (f64::from(u) + 0.5 - k.cx_px) * z / k.fx_px;
                let y = (f64::from(v) + 0.5 - k.cy_px) * z / k.fy_px;
                points.push(Point3::new(x, y, z));
            }
        }
    }
    points
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PlaneFit {
    pub centroid: Point3<f64>,
    /// Unit normal pointing from the plane towards the camera.
    pub normal: Vector3<f64>,
    /// Extent along the plane's horizontal and vertical axes (5th to 95th percentile).
    pub width_m: f64,
    pub height_m: f64,
    pub inliers: usize,
    /// RMS distance of the inliers to the plane.
    pub rms_m: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub(crate) enum PlaneFitError {
    #[error("need at least {needed} depth points, got {got}")]
    TooFewPoints { needed: usize, got: usize },
    #[error("no plane found: the points are degenerate (collinear or all outliers)")]
    NoPlane,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct PlaneFitOptions {
    /// Points this close to a candidate plane are inliers.
    pub inlier_threshold_m: f64,
    pub iterations: usize,
    pub seed: u64,
}

impl Default for PlaneFitOptions {
    fn default() -> Self {
        PlaneFitOptions {
            inlier_threshold_m: 0.03,
            iterations: 300,
            seed: 0,
        }
    }
}

/// Least-squares plane through points: centroid and unit normal (smallest singular vector).
fn least_squares(points: &[Point3<f64>]) -> Option<(Point3<f64>, Vector3<f64>)> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let centroid = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64;
    let m = Matrix3xX::from_fn(n, |r, c| points[c].coords[r] - centroid[r]);
    let svd = (&m * m.transpose()).symmetric_eigen();
    let (i, _) = svd
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let normal = svd.eigenvectors.column(i).into_owned();
    let norm = normal.norm();
    (norm.is_finite() && norm > 0.0).then(|| (Point3::from(centroid), normal / norm))
}

/// Fits the sign plane (camera frame; the camera is at the origin).
pub(crate) fn fit_plane(
    points: &[Point3<f64>],
    options: &PlaneFitOptions,
) -> Result<PlaneFit, PlaneFitError> {
    const MIN_POINTS: usize = 10;
    if points.len() < MIN_POINTS {
        return Err(PlaneFitError::TooFewPoints {
            needed: MIN_POINTS,
            got: points.len(),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut best: Option<(usize, Vector3<f64>, Point3<f64>)> = None;
    for _ in 0..options.iterations.max(1) {
        let a = points[rng.random_range(0..points.len())];
        let b = points[rng.random_range(0..points.len())];
        let c = points[rng.random_range(0..points.len())];
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len < 1e-9 {
            continue;
        }
        let n = n / len;
        let count = points
            .iter()
            .filter(|p| (*p - a).dot(&n).abs() <= options.inlier_threshold_m)
            .count();
        if best.as_ref().is_none_or(|(k, _, _)| count > *k) {
            best = Some((count, n, a));
        }
    }
    let (_, n, a) = best.ok_or(PlaneFitError::NoPlane)?;
    let inliers: Vec<Point3<f64>> = points
        .iter()
        .copied()
        .filter(|p| (p - a).dot(&n).abs() <= options.inlier_threshold_m)
        .collect();
    let (mut centroid, mut normal) = least_squares(&inliers).ok_or(PlaneFitError::NoPlane)?;
    // One more pass with the refined plane keeps inliers consistent with the final fit.
    let refined: Vec<Point3<f64>> = points
        .iter()
        .copied()
        .filter(|p| (p - centroid).dot(&normal).abs() <= options.inlier_threshold_m)
        .collect();
    if refined.len() >= 3 {
        if let Some((c, nn)) = least_squares(&refined) {
            centroid = c;
            normal = nn;
        }
    }
    if normal.dot(&(-centroid.coords)) < 0.0 {
        normal = -normal;
    }
    // Plane axes: horizontal = normal x camera-down (y), vertical = horizontal x normal.
    let mut horizontal = normal.cross(&Vector3::y());
    if horizontal.norm() < 1e-6 {
        horizontal = normal.cross(&Vector3::x());
    }
    let horizontal = horizontal.normalize();
    let vertical = horizontal.cross(&normal).normalize();
    let spread = |axis: &Vector3<f64>| {
        let mut v: Vec<f64> = refined.iter().map(|p| (p - centroid).dot(axis)).collect();
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            return 0.0;
        }
        let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
        // The 5-95% range covers 90% of a uniform spread: scale back to the full extent.
        (q(0.95) - q(0.05)) / 0.9
    };
    let rms_m = (refined
        .iter()
        .map(|p| (p - centroid).dot(&normal).powi(2))
        .sum::<f64>()
        / refined.len().max(1) as f64)
        .sqrt();
    Ok(PlaneFit {
        centroid,
        normal,
        width_m: spread(&horizontal),
        height_m: spread(&vertical),
        inliers: refined.len(),
        rms_m,
    })
}

impl PlaneFit {
    /// The plane in the robot's world frame (map or odometry) for a camera at the robot's
    /// pose, `camera_height_m` above the floor, looking level along the heading: the
    /// `SignPlane` the servo viewpoint takes.
    pub(crate) fn in_world(
        &self,
        robot: &crate::geometry::Pose2,
        camera_height_m: f64,
    ) -> crate::world::SignPlane {
        let (c, s) = (robot.heading_rad.cos(), robot.heading_rad.sin());
        // camera x right, y down, z forward -> world
        let to_world = |v: &Vector3<f64>| Vector3::new(v.x * s + v.z * c, -v.x * c + v.z * s, -v.y);
        let p = to_world(&self.centroid.coords);
        let n = to_world(&self.normal);
        crate::world::SignPlane {
            centroid_m: [robot.x_m + p.x, robot.y_m + p.y, camera_height_m + p.z],
            normal: [n.x, n.y, n.z],
            width_m: self.width_m,
            height_m: self.height_m,
        }
    }
}

/// A detected board as the robot sees it: its plane in the robot's world frame and where
/// the camera stands relative to it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BoardPlane {
    pub plane: crate::world::SignPlane,
    pub distance_m: f64,
    /// Angle between the board's normal and the direction to the camera.
    pub view_angle_deg: f64,
}

/// Share of a detected box trimmed off each side before the plane fit: the box edges
/// often take in wall pixels around the panel.
pub(crate) const BOARD_BOX_SHRINK: f32 = 0.12;

/// How much larger than it looks a board cut by the frame's edge is taken to be.
pub(crate) const CUT_BOARD_GROWTH: f64 = 2.0;

/// Pixels from the frame's edge within which a box counts as cut by it.
pub(crate) const FRAME_EDGE_PX: f32 = 2.0;

/// Whether a box in a `width_px x height_px` frame is cut by its left or right edge, and
/// by its top or bottom edge.
pub(crate) fn cut_by_frame(bbox: [f32; 4], width_px: u32, height_px: u32) -> (bool, bool) {
    let (w, h) = (width_px as f32, height_px as f32);
    (
        bbox[0] < FRAME_EDGE_PX || bbox[2] > w - FRAME_EDGE_PX,
        bbox[1] < FRAME_EDGE_PX || bbox[3] > h - FRAME_EDGE_PX,
    )
}

/// Whether a fitted board plane is upright. A board hangs on a wall or from a ceiling
/// facing sideways: a plane fitted as floor or ceiling means the box took in the wrong
/// pixels, and a robot cannot stand in front of it.
pub(crate) fn is_upright(plane: &crate::world::SignPlane) -> bool {
    plane.normal[2].abs() <= 0.5 && plane.normal[0].hypot(plane.normal[1]) >= 0.5
}

/// Fits the plane of a detected board (`bbox` in pixels) from its depth pixels and places
/// it in the world frame of `robot` (the camera `camera_height_m` above the floor, level,
/// along the heading). The sizes are scaled back up for the trimmed box edges.
///
/// A box that touches the frame's edge shows only part of the board: the board is then
/// taken to be [`CUT_BOARD_GROWTH`] times larger in the cut direction, so that the
/// viewpoint worked out from it stands back far enough to see all of it (a sighting from
/// there measures the whole board).
pub(crate) fn board_plane(
    bbox: [f32; 4],
    depth: &DepthImage,
    k: &CameraIntrinsics,
    robot: &crate::geometry::Pose2,
    camera_height_m: f64,
    seed: u64,
) -> Result<BoardPlane, PlaneFitError> {
    let f = BOARD_BOX_SHRINK;
    let (dw, dh) = ((bbox[2] - bbox[0]) * f, (bbox[3] - bbox[1]) * f);
    let inner = [bbox[0] + dw, bbox[1] + dh, bbox[2] - dw, bbox[3] - dh];
    let points = backproject_box(depth, k, inner.map(f64::from), 3);
    let fit = fit_plane(
        &points,
        &PlaneFitOptions {
            seed,
            ..PlaneFitOptions::default()
        },
    )?;
    let mut plane = fit.in_world(robot, camera_height_m);
    let scale = 1.0 / (1.0 - 2.0 * f64::from(f));
    plane.width_m = (plane.width_m * scale).max(plane.width_m);
    plane.height_m = (plane.height_m * scale).max(plane.height_m);
    // The depth image is registered to the colour image: the box is in its pixels too.
    let (w, h) = depth.size();
    let (cut_across, cut_up_down) = cut_by_frame(bbox, w, h);
    if cut_across {
        plane.width_m *= CUT_BOARD_GROWTH;
    }
    if cut_up_down {
        plane.height_m *= CUT_BOARD_GROWTH;
    }
    let (dx, dy) = (
        plane.centroid_m[0] - robot.x_m,
        plane.centroid_m[1] - robot.y_m,
    );
    let to_camera = (-dy).atan2(-dx);
    let facing = plane.normal[1].atan2(plane.normal[0]);
    Ok(BoardPlane {
        distance_m: dx.hypot(dy),
        view_angle_deg: crate::geometry::wrap_rad(facing - to_camera)
            .abs()
            .to_degrees(),
        plane,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::StandardNormal;

    /// A board `w x h` at `distance` in front of the camera, turned `yaw_deg` about the
    /// vertical axis, sampled on a grid, with depth noise and a share of outliers.
    fn synthetic(
        distance: f64,
        yaw_deg: f64,
        w: f64,
        h: f64,
        noise_m: f64,
        outliers: f64,
        seed: u64,
    ) -> (Vec<Point3<f64>>, Point3<f64>, Vector3<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let yaw = yaw_deg.to_radians();
        let centre = Point3::new(0.2, -0.3, distance);
        let normal = Vector3::new(yaw.sin(), 0.0, -yaw.cos());
        let across = Vector3::new(yaw.cos(), 0.0, yaw.sin());
        let mut pts = Vec::new();
        for i in 0..60 {
            for j in 0..30 {
                let p = centre
                    + across * (w * (i as f64 / 59.0 - 0.5))
                    + Vector3::y() * (h * (j as f64 / 29.0 - 0.5));
                // Depth noise acts along the viewing ray.
                let ray = p.coords.normalize();
                let p = if rng.random::<f64>() < outliers {
                    Point3::from(ray * rng.random_range(0.5..distance * 2.0))
                } else {
                    p + ray * (rng.sample::<f64, _>(StandardNormal) * noise_m)
                };
                pts.push(p);
            }
        }
        (pts, centre, normal)
    }

    #[test]
    fn normal_within_1_degree_and_centroid_within_2_cm_at_1_cm_noise_and_20_percent_outliers() {
        for (seed, distance, yaw) in [
            (1, 2.0, 0.0),
            (2, 3.0, 30.0),
            (3, 4.0, -45.0),
            (4, 2.5, 60.0),
        ] {
            let (pts, centre, normal) = synthetic(distance, yaw, 1.2, 0.6, 0.01, 0.2, seed);
            let fit = fit_plane(
                &pts,
                &PlaneFitOptions {
                    seed,
                    ..Default::default()
                },
            )
            .unwrap();
            let angle = fit.normal.dot(&normal).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(angle < 1.0, "seed {seed}: normal off by {angle} deg");
            assert!(
                (fit.centroid - centre).norm() < 0.02,
                "seed {seed}: centroid off by {} m",
                (fit.centroid - centre).norm()
            );
            assert!(
                fit.normal.dot(&(-fit.centroid.coords)) > 0.0,
                "normal must face the camera"
            );
            assert!(
                (fit.width_m - 1.2).abs() < 0.1 && (fit.height_m - 0.6).abs() < 0.1,
                "{fit:?}"
            );
        }
    }

    #[test]
    fn depth_images_back_project_with_the_intrinsics() {
        let k = CameraIntrinsics::default();
        let (w, h) = (640u32, 480u32);
        // A wall 2 m ahead: 2000 mm everywhere; one hole.
        let mut data = vec![2000u16; (w * h) as usize];
        data[0] = 0;
        let mm = DepthImage::Millimetres {
            width: w,
            height: h,
            data,
        };
        let metres = DepthImage::Metres {
            width: w,
            height: h,
            data: vec![2.0f32; (w * h) as usize],
        };
        for img in [&mm, &metres] {
            let pts = backproject_box(img, &k, [300.0, 200.0, 340.0, 280.0], 2);
            assert_eq!(pts.len(), 20 * 40);
            let fit = fit_plane(&pts, &PlaneFitOptions::default()).unwrap();
            assert!((fit.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-6);
            assert!((fit.centroid.z - 2.0).abs() < 1e-9);
        }
        assert_eq!(mm.depth_m(0, 0), None);
        assert_eq!(mm.depth_m(w, 0), None);
        assert_eq!(
            backproject_box(&mm, &k, [-50.0, -50.0, 1.0, 1.0], 1).len(),
            0
        );
    }

    #[test]
    fn the_fitted_plane_feeds_the_servo_viewpoint() {
        use crate::geometry::Pose2;
        use crate::servo::{canonical_viewpoint, ServoOptions};
        // Board 3 m ahead, turned 40 degrees; robot at (5, 2) facing north.
        let (pts, _, _) = synthetic(3.0, 40.0, 1.2, 0.6, 0.01, 0.2, 9);
        let fit = fit_plane(&pts, &PlaneFitOptions::default()).unwrap();
        let robot = Pose2 {
            x_m: 5.0,
            y_m: 2.0,
            heading_rad: std::f64::consts::FRAC_PI_2,
            level: 0,
        };
        let plane = fit.in_world(&robot, 1.2);
        // Camera-frame (0.2 right, 0.3 up, 3 ahead) is world (5.2, 5.0), 1.5 m high.
        assert!(
            (plane.centroid_m[0] - 5.2).abs() < 0.03 && (plane.centroid_m[1] - 5.0).abs() < 0.03,
            "{plane:?}"
        );
        assert!((plane.centroid_m[2] - 1.5).abs() < 0.03, "{plane:?}");
        let vp = canonical_viewpoint(
            &plane,
            &crate::camera::CameraIntrinsics::default(),
            &ServoOptions::default(),
        )
        .unwrap();
        // The viewpoint lies on the normal, in front of the board, facing it.
        let (dx, dy) = (vp.x_m - plane.centroid_m[0], vp.y_m - plane.centroid_m[1]);
        let n = (plane.normal[0], plane.normal[1]);
        let along = dx * n.0 + dy * n.1;
        let off = (dx * n.1 - dy * n.0).abs();
        assert!(along > 0.5 && off < 1e-9, "along {along} off {off}");
        let facing = vp.heading_rad.cos() * -n.0 + vp.heading_rad.sin() * -n.1;
        assert!(facing > 0.999);
    }

    #[test]
    fn degenerate_input_is_an_error() {
        assert!(matches!(
            fit_plane(&[Point3::origin(); 3], &PlaneFitOptions::default()),
            Err(PlaneFitError::TooFewPoints { .. })
        ));
        let line: Vec<Point3<f64>> = (0..50).map(|i| Point3::new(i as f64, 0.0, 1.0)).collect();
        assert_eq!(
            fit_plane(&line, &PlaneFitOptions::default()),
            Err(PlaneFitError::NoPlane)
        );
    }
}
