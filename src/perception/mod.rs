//! Perception on real sensor data: depth images and the sign-plane fit that feeds the servo
//! viewpoint, and sign parsing by vision-language models. (OCR and detection are still to
//! come.)

pub mod detect;
pub mod mono_depth;
pub mod ocr;
pub mod plane;
pub mod trigger;
pub mod vlm;
