//! Boxes from a vision-language model, as the paper's Gemini variant (`box_2d` as
//! `[ymin, xmin, ymax, xmax]` in 0..1000, or `bbox` in pixels).

use super::Detection;
#[cfg(feature = "vlm")]
use super::{DetectError, SignDetector};
#[cfg(feature = "vlm")]
use image::RgbImage;

/// The prompt for VLM detection: boxes in Gemini's convention.
pub const VLM_DETECTION_PROMPT: &str = "Find every navigational sign (a board with place \
names, arrows or pictograms) in the image. Answer with JSON only: {\"signs\": [{\"box_2d\": \
[ymin, xmin, ymax, xmax], \"score\": 0.0-1.0}]}, coordinates normalised to 0-1000. Use an \
empty list when there is no sign.";

/// Detection by a VLM.
#[cfg(feature = "vlm")]
pub struct VlmDetector {
    pub reader: crate::perception::vlm::VlmReader,
    pub prompt: String,
}

#[cfg(feature = "vlm")]
impl SignDetector for VlmDetector {
    fn name(&self) -> &'static str {
        "vlm"
    }
    fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectError> {
        let png = crate::board_drawing::png_bytes(image);
        let answer = self
            .reader
            .ask(&self.prompt, &png, "image/png", None)
            .map_err(|e| DetectError::Vlm(e.to_string()))?;
        Ok(parse_vlm_boxes(&answer, image.width(), image.height())?)
    }
}

/// Why a VLM's answer gave no boxes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VlmBoxesError {
    #[error("no JSON in the answer")]
    NoJson,
    #[error("the answer has no \"signs\" list")]
    NoSignsList,
    #[error("the answer is not a list of boxes")]
    NotAList,
    #[error("a box without box_2d or bbox: {item}")]
    BoxWithoutCorners { item: String },
}

/// Boxes from a VLM answer: `box_2d` (`[ymin, xmin, ymax, xmax]`, 0..1000) or `bbox`
/// (`[x1, y1, x2, y2]` pixels), in a `signs` list or a bare list; prose and fences allowed.
pub fn parse_vlm_boxes(
    answer: &str,
    width: u32,
    height: u32,
) -> Result<Vec<Detection>, VlmBoxesError> {
    let value =
        crate::perception::vlm::answer::structured_value(answer).ok_or(VlmBoxesError::NoJson)?;
    let items = match &value {
        serde_json::Value::Array(items) => items.clone(),
        serde_json::Value::Object(map) => match map.get("signs").or_else(|| map.get("boxes")) {
            Some(serde_json::Value::Array(items)) => items.clone(),
            _ => return Err(VlmBoxesError::NoSignsList),
        },
        _ => return Err(VlmBoxesError::NotAList),
    };
    let number = |v: &serde_json::Value| v.as_f64().filter(|x| x.is_finite());
    let mut out = Vec::new();
    for item in &items {
        let four = |key: &str| -> Option<[f64; 4]> {
            let list = item.get(key)?.as_array()?;
            if list.len() != 4 {
                return None;
            }
            Some([
                number(&list[0])?,
                number(&list[1])?,
                number(&list[2])?,
                number(&list[3])?,
            ])
        };
        let (w, h) = (f64::from(width), f64::from(height));
        let bbox = if let Some([ymin, xmin, ymax, xmax]) = four("box_2d") {
            [
                xmin / 1000.0 * w,
                ymin / 1000.0 * h,
                xmax / 1000.0 * w,
                ymax / 1000.0 * h,
            ]
        } else if let Some(b) = four("bbox") {
            b
        } else {
            return Err(VlmBoxesError::BoxWithoutCorners {
                item: item.to_string(),
            });
        };
        let bbox = [
            bbox[0].clamp(0.0, w) as f32,
            bbox[1].clamp(0.0, h) as f32,
            bbox[2].clamp(0.0, w) as f32,
            bbox[3].clamp(0.0, h) as f32,
        ];
        if bbox[2] <= bbox[0] || bbox[3] <= bbox[1] {
            continue;
        }
        let score = item.get("score").and_then(number).unwrap_or(1.0) as f32;
        out.push(Detection { bbox, score });
    }
    Ok(out)
}
