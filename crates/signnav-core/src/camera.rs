//! Pinhole camera intrinsics shared by the simulator, the servo geometry and (later)
//! the vision pipeline. Camera frame: x right, y down, z forward (optical).

use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
}

impl CameraIntrinsics {
    /// Square pixels, centred principal point, given horizontal field of view.
    pub fn from_hfov(width_px: u32, height_px: u32, hfov_deg: f64) -> Self {
        let fx = (width_px as f64 / 2.0) / (hfov_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            width_px,
            height_px,
            fx_px: fx,
            fy_px: fx,
            cx_px: width_px as f64 / 2.0,
            cy_px: height_px as f64 / 2.0,
        }
    }

    pub fn hfov_deg(&self) -> f64 {
        let left = (self.cx_px / self.fx_px).atan();
        let right = ((self.width_px as f64 - self.cx_px) / self.fx_px).atan();
        (left + right).to_degrees()
    }

    pub fn vfov_deg(&self) -> f64 {
        let top = (self.cy_px / self.fy_px).atan();
        let bottom = ((self.height_px as f64 - self.cy_px) / self.fy_px).atan();
        (top + bottom).to_degrees()
    }

    /// Projects a point in the camera frame; `None` behind the camera.
    pub fn project(&self, p_camera: &Point3<f64>) -> Option<Point2<f64>> {
        if p_camera.z <= 1e-9 {
            return None;
        }
        Some(Point2::new(
            self.fx_px * p_camera.x / p_camera.z + self.cx_px,
            self.fy_px * p_camera.y / p_camera.z + self.cy_px,
        ))
    }
}

impl Default for CameraIntrinsics {
    /// 640x480 with a 90 degree horizontal field of view.
    fn default() -> Self {
        CameraIntrinsics::from_hfov(640, 480, 90.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_640x480_at_90_degrees() {
        let k = CameraIntrinsics::default();
        assert!((k.hfov_deg() - 90.0).abs() < 1e-9);
        assert!((k.fx_px - 320.0).abs() < 1e-9);
        let p = k.project(&Point3::new(1.0, 0.0, 1.0)).unwrap();
        assert!((p.x - 640.0).abs() < 1e-9);
        assert!(k.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }
}
