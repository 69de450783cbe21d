//! Perception on real sensor data: depth images and the sign-plane fit that feeds the servo
//! viewpoint, corridors from a laser scan, OCR, sign detection, and sign parsing by
//! vision-language models.

pub mod corridor_follow;
pub mod detect;
pub mod mono_depth;
pub mod ocr;
pub mod plane;
pub mod scan;
pub mod sign_reader;
pub mod trigger;
pub mod vlm;
