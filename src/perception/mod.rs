//! Perception on real sensor data: depth images and the sign-plane fit that feeds the servo
//! viewpoint, corridors from a laser scan, OCR, sign detection, sign parsing by
//! vision-language models, and the fusion of many views of one board.

#[cfg(feature = "onnx")]
pub mod board_watch;
pub mod corridor_follow;
#[cfg(feature = "onnx")]
pub mod detect;
#[cfg(feature = "onnx")]
pub mod mono_depth;
#[cfg(feature = "onnx")]
pub mod ocr;
// Without `onnx` only the depth image type is used (the simulator's camera makes one);
// the plane fit serves the detection chains of the rendered camera and the ROS bridge.
#[cfg_attr(not(feature = "onnx"), allow(dead_code))]
pub(crate) mod plane;
pub mod scan;
#[cfg(feature = "onnx")]
pub mod sign_reader;
#[cfg(feature = "onnx")]
pub mod trigger;
#[cfg(feature = "onnx")]
pub mod view_fusion;
pub mod vlm;
