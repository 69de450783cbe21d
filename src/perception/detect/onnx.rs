//! An adapter for open-vocabulary detectors exported to ONNX (GroundingDINO / OWL-ViT
//! style): input and output tensor names, input size, normalisation, box layout and the
//! text prompt (token ids) are configuration.

use super::{DetectError, Detection, SignDetector};
use crate::onnx_runtime::{load_session, OnnxError};
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How an ONNX detector lays out its boxes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnnxBoxLayout {
    /// `[cx, cy, w, h]` in 0..1 of the input (GroundingDINO, OWL-ViT).
    CxcywhNormalized,
    /// `[x1, y1, x2, y2]` in 0..1.
    XyxyNormalized,
    /// `[x1, y1, x2, y2]` in input pixels.
    XyxyPixels,
}

/// Everything about an exported open-vocabulary detector that varies between exports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnnxDetectorConfig {
    pub model: PathBuf,
    pub image_input: String,
    pub input_width: u32,
    pub input_height: u32,
    /// Per-channel (RGB) mean and std applied to v/255.
    pub mean: [f32; 3],
    pub std: [f32; 3],
    /// Token ids of the text prompt (e.g. "sign . signboard ."), already tokenised for
    /// the model, fed to `text_input` (and an all-ones `text_mask_input` if named).
    pub prompt_token_ids: Vec<i64>,
    pub text_input: Option<String>,
    pub text_mask_input: Option<String>,
    pub boxes_output: String,
    pub scores_output: String,
    pub box_layout: OnnxBoxLayout,
    /// Scores are logits: apply a sigmoid. With a per-token last axis, the max is used.
    pub scores_are_logits: bool,
    pub score_threshold: f32,
}

impl Default for OnnxDetectorConfig {
    fn default() -> Self {
        OnnxDetectorConfig {
            model: PathBuf::new(),
            image_input: "pixel_values".into(),
            input_width: 800,
            input_height: 800,
            mean: [0.485, 0.456, 0.406],
            std: [0.229, 0.224, 0.225],
            prompt_token_ids: Vec::new(),
            text_input: None,
            text_mask_input: None,
            boxes_output: "boxes".into(),
            scores_output: "scores".into(),
            box_layout: OnnxBoxLayout::CxcywhNormalized,
            scores_are_logits: true,
            score_threshold: 0.3,
        }
    }
}

pub struct OnnxDetector {
    session: ort::session::Session,
    pub config: OnnxDetectorConfig,
}

/// Largest model input side a config may ask for (an input tensor is 3 x side x side).
pub const MAX_ONNX_INPUT_SIDE_PX: u32 = 4096;
/// Most prompt tokens a config may give.
pub const MAX_PROMPT_TOKENS: usize = 4096;

impl OnnxDetectorConfig {
    /// The first setting out of its range: sizes from a file become tensor allocations.
    pub fn check(&self) -> Result<(), DetectError> {
        let side = |name: &str, v: u32| {
            if (1..=MAX_ONNX_INPUT_SIDE_PX).contains(&v) {
                Ok(())
            } else {
                Err(DetectError::Config(format!(
                    "{name} must be 1..={MAX_ONNX_INPUT_SIDE_PX} pixels, got {v}"
                )))
            }
        };
        side("input_width", self.input_width)?;
        side("input_height", self.input_height)?;
        if self.prompt_token_ids.len() > MAX_PROMPT_TOKENS {
            return Err(DetectError::Config(format!(
                "prompt_token_ids holds {} tokens, at most {MAX_PROMPT_TOKENS}",
                self.prompt_token_ids.len()
            )));
        }
        let finite = self.mean.iter().chain(&self.std).all(|v| v.is_finite())
            && self.std.iter().all(|v| *v > 0.0);
        if !finite {
            return Err(DetectError::Config(
                "mean must be finite and std finite and positive".into(),
            ));
        }
        if !(self.score_threshold.is_finite() && (0.0..=1.0).contains(&self.score_threshold)) {
            return Err(DetectError::Config(format!(
                "score_threshold must be in 0..=1, got {}",
                self.score_threshold
            )));
        }
        Ok(())
    }
}

impl OnnxDetector {
    pub fn load(models_dir: &Path, config: OnnxDetectorConfig) -> Result<Self, DetectError> {
        config.check()?;
        if !config.model.is_file() {
            return Err(OnnxError::Missing {
                what: "the ONNX detector model",
                path: config.model.display().to_string(),
            }
            .into());
        }
        let session = load_session(models_dir, &config.model, 2)?;
        Ok(OnnxDetector { session, config })
    }
}

impl SignDetector for OnnxDetector {
    fn name(&self) -> &'static str {
        "onnx"
    }
    fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectError> {
        use ort::value::Tensor;
        let c = &self.config;
        let (iw, ih) = (c.input_width.max(1), c.input_height.max(1));
        let data = crate::onnx_runtime::normalized_rgb_planes(image, iw, ih, c.mean, c.std);
        let runtime = |e: ort::Error| DetectError::Onnx(OnnxError::Runtime(e.to_string()));
        let mut inputs: Vec<(String, ort::value::DynValue)> = vec![(
            c.image_input.clone(),
            Tensor::from_array(([1usize, 3, ih as usize, iw as usize], data))
                .map_err(runtime)?
                .into_dyn(),
        )];
        if let Some(name) = &c.text_input {
            let n = c.prompt_token_ids.len();
            inputs.push((
                name.clone(),
                Tensor::from_array(([1usize, n], c.prompt_token_ids.clone()))
                    .map_err(runtime)?
                    .into_dyn(),
            ));
            if let Some(mask) = &c.text_mask_input {
                inputs.push((
                    mask.clone(),
                    Tensor::from_array(([1usize, n], vec![1i64; n]))
                        .map_err(runtime)?
                        .into_dyn(),
                ));
            }
        }
        let outputs = self.session.run(inputs).map_err(runtime)?;
        let boxes_value = outputs
            .get(c.boxes_output.as_str())
            .ok_or_else(|| DetectError::Output(format!("no output named {:?}", c.boxes_output)))?;
        let (bshape, boxes) = boxes_value.try_extract_tensor::<f32>().map_err(runtime)?;
        let scores_value = outputs
            .get(c.scores_output.as_str())
            .ok_or_else(|| DetectError::Output(format!("no output named {:?}", c.scores_output)))?;
        let (sshape, scores) = scores_value.try_extract_tensor::<f32>().map_err(runtime)?;
        let n = boxes.len() / 4;
        if boxes.len() % 4 != 0 || bshape.last().copied() != Some(4) {
            return Err(DetectError::Output(format!(
                "boxes have shape {bshape:?}, expected [.., N, 4]"
            )));
        }
        if n == 0 || scores.len() % n != 0 {
            return Ok(Vec::new());
        }
        let per_box = scores.len() / n;
        let _ = sshape;
        let (sx, sy) = (image.width() as f32, image.height() as f32);
        let mut out = Vec::new();
        for i in 0..n {
            let raw = scores[i * per_box..(i + 1) * per_box]
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max);
            let score = if c.scores_are_logits {
                1.0 / (1.0 + (-raw).exp())
            } else {
                raw
            };
            if score.is_nan() || score < c.score_threshold {
                continue;
            }
            let b = &boxes[i * 4..i * 4 + 4];
            let [x1, y1, x2, y2] = match c.box_layout {
                OnnxBoxLayout::CxcywhNormalized => [
                    (b[0] - b[2] / 2.0) * sx,
                    (b[1] - b[3] / 2.0) * sy,
                    (b[0] + b[2] / 2.0) * sx,
                    (b[1] + b[3] / 2.0) * sy,
                ],
                OnnxBoxLayout::XyxyNormalized => [b[0] * sx, b[1] * sy, b[2] * sx, b[3] * sy],
                OnnxBoxLayout::XyxyPixels => [
                    b[0] * sx / iw as f32,
                    b[1] * sy / ih as f32,
                    b[2] * sx / iw as f32,
                    b[3] * sy / ih as f32,
                ],
            };
            if [x1, y1, x2, y2].iter().all(|v| v.is_finite()) && x2 > x1 && y2 > y1 {
                out.push(Detection {
                    bbox: [x1.max(0.0), y1.max(0.0), x2.min(sx), y2.min(sy)],
                    score,
                });
            }
        }
        out.sort_by(|a, b| b.score.total_cmp(&a.score));
        Ok(out)
    }
}
