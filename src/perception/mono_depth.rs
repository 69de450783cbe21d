//! Depth from a single RGB image with an ONNX monocular depth model (MiDaS / Depth
//! Anything style exports), for robots without a depth camera. Input size, tensor names,
//! normalisation and the output's meaning (metric depth, or inverse depth with a scale and
//! shift) are configuration; the output is resized back to the image and returned as a
//! [`DepthImage`] in metres, which the plane fit takes like a depth camera's.

use super::plane::DepthImage;
use crate::onnx_runtime::{load_session, OnnxError};
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthOutput {
    /// depth_m = scale * y + shift
    Metric,
    /// depth_m = 1 / (scale * y + shift) (relative inverse depth, as MiDaS)
    InverseDepth,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MonoDepthConfig {
    pub model: PathBuf,
    pub input: String,
    pub output: String,
    pub input_width: u32,
    pub input_height: u32,
    /// Per-channel (RGB) mean and std applied to v/255.
    pub mean: [f32; 3],
    pub std: [f32; 3],
    pub output_kind: DepthOutput,
    pub scale: f32,
    pub shift: f32,
}

impl Default for MonoDepthConfig {
    fn default() -> Self {
        MonoDepthConfig {
            model: PathBuf::new(),
            input: "image".into(),
            output: "depth".into(),
            input_width: 518,
            input_height: 518,
            mean: [0.485, 0.456, 0.406],
            std: [0.229, 0.224, 0.225],
            output_kind: DepthOutput::Metric,
            scale: 1.0,
            shift: 0.0,
        }
    }
}

pub struct MonoDepth {
    session: ort::session::Session,
    pub config: MonoDepthConfig,
}

impl MonoDepth {
    pub fn load(models_dir: &Path, config: MonoDepthConfig) -> Result<Self, OnnxError> {
        if !config.model.is_file() {
            return Err(OnnxError::Missing {
                what: "the monocular depth model",
                path: config.model.display().to_string(),
            });
        }
        Ok(MonoDepth {
            session: load_session(models_dir, &config.model, 2)?,
            config,
        })
    }

    /// Depth in metres for every pixel of `image` (0 where the model gives nonsense).
    pub fn estimate(&mut self, image: &RgbImage) -> Result<DepthImage, OnnxError> {
        use ort::value::Tensor;
        let c = &self.config;
        let (iw, ih) = (c.input_width.max(1), c.input_height.max(1));
        let data = crate::onnx_runtime::normalized_rgb_planes(image, iw, ih, c.mean, c.std);
        let runtime = |e: ort::Error| OnnxError::Runtime(e.to_string());
        let tensor =
            Tensor::from_array(([1usize, 3, ih as usize, iw as usize], data)).map_err(runtime)?;
        let outputs = self
            .session
            .run(ort::inputs![c.input.as_str() => tensor])
            .map_err(runtime)?;
        let value = outputs.get(c.output.as_str()).ok_or_else(|| {
            OnnxError::Runtime(format!("the depth model has no output {:?}", c.output))
        })?;
        let (shape, raw) = value.try_extract_tensor::<f32>().map_err(runtime)?;
        let dims: Vec<usize> = shape.iter().map(|&d| d.max(0) as usize).collect();
        let (oh, ow) = match dims.as_slice() {
            [.., h, w] if h * w == raw.len() => (*h, *w),
            _ => {
                return Err(OnnxError::Runtime(format!(
                    "depth output shape {shape:?} is not [.., H, W]"
                )))
            }
        };
        let metres = |y: f32| -> f32 {
            let v = c.scale * y + c.shift;
            let d = match c.output_kind {
                DepthOutput::Metric => v,
                DepthOutput::InverseDepth if v > 1e-6 => 1.0 / v,
                DepthOutput::InverseDepth => 0.0,
            };
            if d.is_finite() && d > 0.0 {
                d
            } else {
                0.0
            }
        };
        // Bilinear resize of the depth map to the image.
        let (w, h) = image.dimensions();
        let mut out = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            let fy = ((y as f32 + 0.5) * oh as f32 / h as f32 - 0.5).clamp(0.0, oh as f32 - 1.0);
            let (y0, ay) = (fy.floor() as usize, fy - fy.floor());
            let y1 = (y0 + 1).min(oh - 1);
            for x in 0..w {
                let fx =
                    ((x as f32 + 0.5) * ow as f32 / w as f32 - 0.5).clamp(0.0, ow as f32 - 1.0);
                let (x0, ax) = (fx.floor() as usize, fx - fx.floor());
                let x1 = (x0 + 1).min(ow - 1);
                let at = |yy: usize, xx: usize| raw[yy * ow + xx];
                let v = (at(y0, x0) * (1.0 - ax) + at(y0, x1) * ax) * (1.0 - ay)
                    + (at(y1, x0) * (1.0 - ax) + at(y1, x1) * ax) * ay;
                out.push(metres(v));
            }
        }
        Ok(DepthImage::Metres {
            width: w,
            height: h,
            data: out,
        })
    }
}
