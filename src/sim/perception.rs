//! Perception models of the simulator: how a parser reads a sign from a viewpoint. The
//! trait every simulated parser implements, its errors, and the short ones (oracle,
//! recorded, vlm); the noisy model is `sim::noisy_perception`, the offline reader
//! `sim::offline_perception`.

use crate::floorplan::SignFeature;
use crate::world::SignReading;
use rand_chacha::ChaCha8Rng;

/// How the camera sits relative to a sign when it is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewGeometry {
    pub distance_m: f64,
    /// Angle between the board's normal and the direction to the camera.
    pub view_angle_deg: f64,
}

/// Why a parser gave no reading. The world answers the core with its message (a
/// `SignRead` whose result is the text, as recordings keep it).
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("sign {sign_id} has no recorded reading")]
    NoRecordedReading { sign_id: i64 },
    #[error(
        "board {track_id} matches no sign of the floor plan, and the {parser} parser reads only \
         floor-plan signs (use a VLM)"
    )]
    NotAPlanSign { track_id: i64, parser: &'static str },
    #[cfg(feature = "vlm")]
    #[error("VLM: {0}")]
    Vlm(#[from] crate::perception::vlm::VlmError),
    #[error("VLM: no place agreed on by half the answers ({})", errors.join("; "))]
    NoAgreement { errors: Vec<String> },
    #[cfg(feature = "onnx")]
    #[error("offline reader: {0}")]
    Offline(#[from] crate::onnx_runtime::OnnxError),
    #[error("offline reader: no cue read")]
    NothingRead,
    /// The world could not give the parser a crop (no such board, not in view, cut by the
    /// frame's edge).
    #[error("{0}")]
    NoCrop(String),
}

impl ReadError {
    /// Whether the reader's endpoint is down (no connection, timeouts, 5xx, the circuit
    /// breaker open) rather than the board unreadable: the core waits such an outage out
    /// instead of giving the board up (`WorldResponse::Unavailable`).
    pub fn is_outage(&self) -> bool {
        match self {
            #[cfg(feature = "vlm")]
            ReadError::Vlm(e) => {
                e.is_endpoint_failure()
                    || matches!(e, crate::perception::vlm::VlmError::CircuitOpen { .. })
            }
            _ => false,
        }
    }
}

/// What a world answers the core for one read: the reading, a failed read (its reason, as
/// recordings keep it) or, while the reader's endpoint is down, `Unavailable`.
pub fn reading_response(result: Result<SignReading, ReadError>) -> crate::world::WorldResponse {
    use crate::world::WorldResponse;
    match result {
        Err(e) if e.is_outage() => WorldResponse::Unavailable {
            reason: e.to_string(),
        },
        result => WorldResponse::Reading {
            result: result.map_err(|e| e.to_string()),
        },
    }
}

/// Why a perception model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[cfg(feature = "onnx")]
    #[error("the offline parser needs the OCR models: {0}")]
    OcrModels(#[source] crate::onnx_runtime::OnnxError),
    #[error(
        "vlm perception needs a VLM endpoint: build it with VlmPerception (the CLI does so from \
         --endpoint/--vlm-config)"
    )]
    NeedsEndpoint,
    #[error("rendered is a camera, not a parser: its crops are read by --parser")]
    CameraNotParser,
    #[error(
        "{kind} perception needs the `{feature}` feature, which this signnav was built \
         without (build it with `--features {feature}`; it is on by default)"
    )]
    NotBuilt {
        kind: &'static str,
        feature: &'static str,
    },
    #[error("unknown perception {name:?} (expected one of {})", PerceptionKind::ALL.map(PerceptionKind::name).join(", "))]
    UnknownKind { name: String },
    #[error("perception model {name}: {message} (write one with `signnav eval calibrate --out`)")]
    BadModel { name: String, message: String },
}

/// A sign reader. Implementations must be deterministic given the RNG.
pub trait PerceptionModel: Send {
    fn name(&self) -> &'static str;
    fn read(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError>;

    /// Reads the sign from a camera crop (`rendered` camera). Models that do not look at
    /// pixels read the sign as [`PerceptionModel::read`] does.
    fn read_crop(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        _crop: &image::RgbImage,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        self.read(sign, view, rng)
    }

    /// The places of the building, for readers that snap what they read to known names
    /// (the VLM gets them in its prompt). Others ignore them.
    fn know_places(&mut self, _places: &[String]) {}

    /// Another crop of tracked board `track_id` (a view of it on the way to its
    /// viewpoint), for the next [`PerceptionModel::read_unmapped_crop`] of it to fuse
    /// with. Models that read one crop at a time ignore it.
    fn add_view(&mut self, _track_id: i64, _crop: &image::RgbImage) {}

    /// Reads a board that is on no floor plan (a robot's tracker found it) from its crop.
    /// Only models that look at pixels can; the others say so.
    fn read_unmapped_crop(
        &mut self,
        track_id: i64,
        _crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        Err(ReadError::NotAPlanSign {
            track_id,
            parser: self.name(),
        })
    }
}

/// Reads exactly the cues printed on the sign.
pub struct OraclePerception;

impl PerceptionModel for OraclePerception {
    fn name(&self) -> &'static str {
        "oracle"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        Ok(SignReading {
            track_id: sign.id,
            cues: sign.cues.clone(),
            errors: Vec::new(),
        })
    }
}

/// Returns the sign's recorded `reading` (what a real parser read), and fails on signs
/// without one, as a parser that returned nothing would.
pub struct RecordedPerception;

impl PerceptionModel for RecordedPerception {
    fn name(&self) -> &'static str {
        "recorded"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        match &sign.reading {
            Some(cues) => Ok(SignReading {
                track_id: sign.id,
                cues: cues.clone(),
                errors: Vec::new(),
            }),
            None => Err(ReadError::NoRecordedReading { sign_id: sign.id }),
        }
    }
}

/// Sign parsing by a vision-language model: the board is drawn as the camera crop
/// ([`crate::board_drawing`]) and sent with the structured prompt; the voted answer is the
/// reading. A failed or unreadable parse is an error on the read, and the mission goes on.
#[cfg(feature = "vlm")]
pub struct VlmPerception {
    pub reader: crate::perception::vlm::VlmReader,
    /// The filled prompt (known places of the floor plan included).
    pub prompt: String,
    pub crop_width_px: u32,
}

#[cfg(feature = "vlm")]
impl PerceptionModel for VlmPerception {
    fn name(&self) -> &'static str {
        "vlm"
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        let crop = crate::board_drawing::render_board(sign, self.crop_width_px);
        self.parse_image(sign, &crop)
    }

    /// A camera crop goes as pixels only: no floor-plan key, so a replay server has to
    /// answer from what the image shows.
    fn read_crop(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        crop: &image::RgbImage,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        self.parse_png(sign.id, &crate::board_drawing::png_bytes(crop), None)
    }

    fn read_unmapped_crop(
        &mut self,
        track_id: i64,
        crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        self.parse_png(track_id, &crate::board_drawing::png_bytes(crop), None)
    }
}

#[cfg(feature = "vlm")]
impl VlmPerception {
    fn parse_image(
        &mut self,
        sign: &SignFeature,
        crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        let png = crate::board_drawing::png_bytes(crop);
        self.parse_png(sign.id, &png, Some(&sign.replay_key()))
    }

    fn parse_png(
        &mut self,
        track_id: i64,
        png: &[u8],
        key: Option<&str>,
    ) -> Result<SignReading, ReadError> {
        let voted = self
            .reader
            .read(&self.prompt, png, "image/png", key)
            .map_err(ReadError::Vlm)?;
        if voted.cues.is_empty() {
            return Err(ReadError::NoAgreement {
                errors: voted.errors,
            });
        }
        Ok(SignReading {
            track_id,
            cues: voted.cues.into_iter().map(|v| v.cue).collect(),
            errors: voted.errors,
        })
    }
}

/// The perception models by the names the command line, reports and recordings use
/// (`noisy-uncalibrated` for `NoisyUncalibrated`). `Rendered` is a camera, not a parser:
/// frames are rendered and the real chain runs on them, the crops read by another kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum PerceptionKind {
    /// Reads exactly the cues printed on the sign.
    Oracle,
    /// The sign's recorded reading (what a real parser read); fails on signs without one.
    Recorded,
    /// Errors drawn at the rates calibrated from Gemini-2.0-Flash's released answers.
    Noisy,
    /// Errors drawn at hand-set rates (for comparison with the calibrated ones).
    NoisyUncalibrated,
    /// The offline sign reader on the board as the camera would crop it (no network).
    Offline,
    /// A VLM endpoint (`--endpoint` or `--vlm-config`).
    Vlm,
    /// Rendered camera frames through the real chain; the crops read by `--parser`.
    Rendered,
}

impl PerceptionKind {
    pub const ALL: [PerceptionKind; 7] = [
        PerceptionKind::Oracle,
        PerceptionKind::Recorded,
        PerceptionKind::Noisy,
        PerceptionKind::NoisyUncalibrated,
        PerceptionKind::Offline,
        PerceptionKind::Vlm,
        PerceptionKind::Rendered,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PerceptionKind::Oracle => "oracle",
            PerceptionKind::Recorded => "recorded",
            PerceptionKind::Noisy => "noisy",
            PerceptionKind::NoisyUncalibrated => "noisy-uncalibrated",
            PerceptionKind::Offline => "offline",
            PerceptionKind::Vlm => "vlm",
            PerceptionKind::Rendered => "rendered",
        }
    }

    pub fn from_name(name: &str) -> Option<PerceptionKind> {
        PerceptionKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the kind reads a crop's pixels (and so runs on a robot's camera).
    pub fn reads_pixels(self) -> bool {
        matches!(self, PerceptionKind::Offline | PerceptionKind::Vlm)
    }
}

impl std::fmt::Display for PerceptionKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
