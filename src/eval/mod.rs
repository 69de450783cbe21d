//! The paper's benchmark metrics (`signnav eval`): sign recognition and the full
//! detection + recognition pipeline, on the released data format.

pub mod calibrate;
pub mod cue_table;
pub mod detection;
#[cfg(feature = "onnx")]
pub mod embedding;
#[cfg(not(feature = "onnx"))]
#[path = "embedding_unbuilt.rs"]
pub mod embedding;
pub mod recognition;
