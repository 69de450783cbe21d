//! The rendered camera in a build without the `onnx` feature (its board detector and OCR
//! trigger are ONNX models): a type with no values, so no `SimWorld` has a rendered camera
//! and every path through one is unreachable, which the compiler checks. `mission` and
//! `bench` refuse `rendered` perception up front in such a build.

use super::camera_render::CameraPose;
use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use crate::world::SignSighting;
use image::RgbImage;

pub use crate::mission::report::RenderedStats;
/// No crop is ever asked of a camera that cannot exist.
pub use std::convert::Infallible as CropError;

/// No rendered camera can be built without `onnx`.
pub enum RenderedCamera {}

/// Receives every rendered frame, RGB and depth (never called: there is no such camera).
pub type FrameSink = Box<dyn FnMut(&RgbImage, &[f32]) + Send>;

impl RenderedCamera {
    pub fn stats(&self) -> RenderedStats {
        match *self {}
    }

    pub fn on_frame(&mut self, _: FrameSink) {
        match *self {}
    }

    pub fn sightings(
        &mut self,
        _: &FloorPlan,
        _: &CameraIntrinsics,
        _: &CameraPose,
        _: &Pose2,
        _: f64,
    ) -> Vec<SignSighting> {
        match *self {}
    }

    pub fn track_centroid(&self, _: i64) -> Option<[f64; 3]> {
        match *self {}
    }

    pub fn settled(&mut self) {
        match *self {}
    }

    pub fn set_door_plates(&mut self, _: Vec<crate::floorplan::SignFeature>) {
        match *self {}
    }

    pub fn plates_near(&mut self, _: [f64; 2], _: f64, _: f64) -> Vec<String> {
        match *self {}
    }

    pub fn count_read(&mut self, _: bool) {
        match *self {}
    }

    pub fn crop_of_track(
        &mut self,
        _: &FloorPlan,
        _: &CameraIntrinsics,
        _: &CameraPose,
        _: &Pose2,
        _: i64,
        _: f64,
    ) -> Result<RgbImage, CropError> {
        match *self {}
    }
}
