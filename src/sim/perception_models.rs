//! The simulated perception model of a kind or a name, as the command line, reports and
//! recordings choose it: apart from the models themselves (`super::perception`, `super::noisy_perception`), since
//! the offline reader (`super::offline_perception`) is built on their trait.

use super::noisy_perception::{NoiseRates, NoisyPerception};
use super::perception::{
    ModelError, OraclePerception, PerceptionKind, PerceptionModel, RecordedPerception,
};

/// The simulated perception model of a kind. `vlm` needs an endpoint and `rendered` is a
/// camera: both are built by the command line, and asking here for them is an error.
pub fn perception_model(kind: PerceptionKind) -> Result<Box<dyn PerceptionModel>, ModelError> {
    match kind {
        PerceptionKind::Oracle => Ok(Box::new(OraclePerception)),
        PerceptionKind::Recorded => Ok(Box::new(RecordedPerception)),
        PerceptionKind::Noisy => Ok(Box::new(NoisyPerception {
            rates: NoiseRates::default(),
        })),
        PerceptionKind::NoisyUncalibrated => Ok(Box::new(NoisyPerception {
            rates: NoiseRates::uncalibrated(),
        })),
        #[cfg(feature = "onnx")]
        PerceptionKind::Offline => Ok(Box::new(
            super::offline_perception::OfflinePerception::load(Vec::new())?,
        )),
        #[cfg(not(feature = "onnx"))]
        PerceptionKind::Offline => Err(ModelError::NotBuilt {
            kind: "offline",
            feature: "onnx",
        }),
        PerceptionKind::Vlm => Err(ModelError::NeedsEndpoint),
        PerceptionKind::Rendered => Err(ModelError::CameraNotParser),
    }
}

/// The perception model of a name (a recording's header, a report): as
/// [`perception_model`], with an error naming every kind for a name that is none.
pub fn perception_by_name(name: &str) -> Result<Box<dyn PerceptionModel>, ModelError> {
    match PerceptionKind::from_name(name) {
        Some(kind) => perception_model(kind),
        None => Err(ModelError::UnknownKind {
            name: name.to_string(),
        }),
    }
}
