//! Perception on real sensor data. So far: depth images and the sign-plane fit that feeds
//! the servo viewpoint. (OCR, detection and VLM parsing are still to come.)

pub mod plane;
