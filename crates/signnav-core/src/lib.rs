//! signnav's core: everything a mission decides, with nothing that talks to a network, a
//! GPU runtime or ROS. The world boundary (`world`), the behaviour tree (`bt`), the mission
//! that ticks it (`mission`), floor plans parsed from text (`floorplan`), cues (`cue`), the
//! topo-semantic belief and planner (`topomap`), the visual servo (`servo`), frames and
//! poses (`geometry`, `camera`), bounds on outside input (`limits`) and small statistics
//! (`stats`).
//!
//! The `signnav` crate re-exports these modules under the same names, so
//! `signnav::mission` and `signnav_core::mission` are one module. See ARCHITECTURE.md for
//! the codemap and the dependency rules this crate is the compiler's half of.

#![warn(unreachable_pub)]

pub mod bt;
pub mod camera;
pub mod cue;
pub mod floorplan;
pub mod geometry;
pub mod input_file;
pub mod limits;
pub mod mission;
pub mod room_range;
pub mod servo;
pub mod stats;
pub mod topomap;
pub mod world;
