//! signnav: robot navigation by reading navigational signs.
//!
//! See ARCHITECTURE.md for the bird's-eye view and the codemap.

pub mod bench;
pub mod bt;
pub mod camera;
pub mod cli;
pub mod cue;
pub mod eval;
pub mod floorplan;
pub mod font;
pub mod geometry;
pub mod limits;
pub mod mission;
pub mod onnx_runtime;
pub mod perception;
pub mod render;
pub mod replay;
#[cfg(feature = "ros")]
pub mod ros;
pub mod servo;
pub mod sim;
pub mod topomap;
pub mod world;
