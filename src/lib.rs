//! signnav: robot navigation by reading navigational signs.
//!
//! See ARCHITECTURE.md for the bird's-eye view and the codemap.
//!
//! The core lives in the `signnav-core` crate (no network, ONNX or ROS crate can reach
//! it); its modules are re-exported here under their own names, so `crate::mission` in
//! this crate and `signnav::mission` for users are the core's modules.

#![warn(unreachable_pub)]

pub use signnav_core::{
    bt, camera, cue, floorplan, geometry, input_file, limits, mission, room_range, servo, stats,
    topomap, world,
};

pub mod bench;
pub mod board_drawing;
pub mod eval;
pub mod font;
pub mod mcap_run;
#[cfg(feature = "onnx")]
pub mod onnx_runtime;
pub mod osm;
pub mod perception;
pub mod pyliteral;
#[cfg(feature = "plots")]
pub mod render;
pub mod replay;
#[cfg(feature = "ros")]
pub mod ros;
pub mod ros_msgs;
pub mod sim;
pub mod tree_xml;
