//! `sim-robot`'s camera messages: a rendered frame as the rgb8 image, the 32FC1 depth
//! image and the camera info a robot's camera driver publishes.

use crate::camera::CameraIntrinsics;
use crate::ros::msgs::*;

/// The camera's three messages for one rendered frame: rgb8 image, 32FC1 depth in metres
/// (0 where nothing was hit) and the intrinsics, all stamped alike.
pub(super) fn camera_messages(
    frame: crate::sim::camera_render::RenderedFrame,
    k: &CameraIntrinsics,
    stamp: Time,
) -> (Image, Image, CameraInfo) {
    let camera_header = Header {
        stamp,
        frame_id: "camera_optical".into(),
    };
    let (w, h) = frame.rgb.dimensions();
    let image = Image {
        header: camera_header.clone(),
        height: h,
        width: w,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: w * 3,
        data: frame.rgb.into_raw(),
    };
    let depth_bytes: Vec<u8> = frame
        .depth_m
        .iter()
        .flat_map(|d| if d.is_finite() { *d } else { 0.0 }.to_le_bytes())
        .collect();
    let depth = Image {
        header: camera_header.clone(),
        height: h,
        width: w,
        encoding: "32FC1".into(),
        is_bigendian: 0,
        step: w * 4,
        data: depth_bytes,
    };
    let info = CameraInfo {
        header: camera_header,
        height: h,
        width: w,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k.fx_px, 0.0, k.cx_px, 0.0, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        ..CameraInfo::default()
    };
    (image, depth, info)
}
