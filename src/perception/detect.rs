//! Sign detection: boxes with scores, in the layout `signnav eval detection` reads
//! (`{"image", "bbox": [x1, y1, x2, y2], "score"}`, `--box-format xyxy`).
//!
//! Three detectors behind one trait:
//! - [`BoardDetector`], built in and offline: signs are uniform panels with rows of text,
//!   so each OCR text line (arrow glyphs included) seeds a flood fill of the colour around
//!   it; the filled region's bounds are the board, and lines whose boards overlap are one
//!   board. Text painted straight on a wall or floor floods out of the frame and is dropped.
//!   A text box that overflows its panel (a door plate's name fills the plate) floods the
//!   colour between its glyphs instead, held to half its difference from the surround.
//! - [`OnnxDetector`], an adapter for open-vocabulary detectors exported to ONNX
//!   (GroundingDINO / OWL-ViT style): input and output tensor names, input size,
//!   normalisation, box layout, and the text prompt (token ids) are configuration.
//! - [`VlmDetector`]: boxes from a vision-language model, as the paper's Gemini variant
//!   (`box_2d` as `[ymin, xmin, ymax, xmax]` in 0..1000, or `bbox` in pixels).
//!
//! Long because each detector keeps its adapter and its tests together (the code itself
//! is about 660 lines, the grouping's panel rules most of the growth).

use super::ocr::{OcrEngine, TextLine};
use super::trigger::iou;
use crate::onnx_runtime::{load_session, OnnxError};
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A detected sign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// `[x1, y1, x2, y2]`, pixels.
    pub bbox: [f32; 4],
    pub score: f32,
}

#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    #[error(transparent)]
    Onnx(#[from] OnnxError),
    #[error("VLM detection: {0}")]
    Vlm(String),
    #[error("VLM detection: {0}")]
    VlmAnswer(#[from] VlmBoxesError),
    #[error("detector output: {0}")]
    Output(String),
    #[error("ONNX detector config: {0}")]
    Config(String),
}

pub trait SignDetector {
    fn name(&self) -> &'static str;
    fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectError>;
}

/// The built-in detector: OCR lines grouped into uniform panels.
pub struct BoardDetector {
    pub ocr: OcrEngine,
    pub grouping: BoardGrouping,
}

impl BoardDetector {
    pub fn new(ocr: OcrEngine) -> Self {
        BoardDetector {
            ocr,
            grouping: BoardGrouping::default(),
        }
    }
}

/// How text lines become boards (the half of [`BoardDetector`] that needs no model, so the
/// trigger's lines can be grouped without reading the frame again).
#[derive(Clone, Debug, PartialEq)]
pub struct BoardGrouping {
    /// Mean absolute RGB difference for a pixel to count as panel colour.
    pub colour_tolerance: f32,
    /// Lines below this recognition confidence (and not arrows) do not seed boards.
    pub min_line_confidence: f32,
}

impl Default for BoardGrouping {
    fn default() -> Self {
        BoardGrouping {
            colour_tolerance: 28.0,
            min_line_confidence: 0.5,
        }
    }
}

impl BoardGrouping {
    /// Boards from lines already read (the trigger has them), without running OCR again.
    pub fn boards_from_lines(&self, image: &RgbImage, lines: &[TextLine]) -> Vec<Detection> {
        let (w, h) = image.dimensions();
        let mut labels = FloodLabels::new(w, h);
        let mut boards: Vec<(Detection, usize)> = Vec::new();
        for line in lines {
            let arrows_only =
                !line.text.is_empty() && super::ocr::split_arrows(&line.text).1.is_empty();
            if line.confidence < self.min_line_confidence && !arrows_only {
                continue;
            }
            let b = line.bounds_px();
            let Some(panel) = self.panel_colour(image, b) else {
                continue;
            };
            let Some(region) = self.flood(image, b, &panel, &mut labels) else {
                continue;
            };
            // A "panel" that fills the frame is a wall, not a board.
            let area = (region[2] - region[0]) * (region[3] - region[1]);
            if area > 0.8 * (w * h) as f32 {
                continue;
            }
            let score = line.box_score.min(1.0) * 0.5 + line.confidence.min(1.0) * 0.5;
            match boards.iter_mut().find(|(d, _)| overlaps(&d.bbox, &region)) {
                Some((d, n)) => {
                    d.bbox = union(&d.bbox, &region);
                    d.score = (d.score * *n as f32 + score) / (*n + 1) as f32;
                    *n += 1;
                }
                None => boards.push((
                    Detection {
                        bbox: region,
                        score,
                    },
                    1,
                )),
            }
        }
        // Merging can make two boards overlap: merge again until stable.
        let mut merged: Vec<(Detection, usize)> = Vec::new();
        for (d, n) in boards {
            match merged.iter_mut().find(|(m, _)| overlaps(&m.bbox, &d.bbox)) {
                Some((m, k)) => {
                    m.bbox = union(&m.bbox, &d.bbox);
                    m.score = (m.score * *k as f32 + d.score * n as f32) / (*k + n) as f32;
                    *k += n;
                }
                None => merged.push((d, n)),
            }
        }
        // More text rows, more confidence that this is a sign.
        let mut out: Vec<Detection> = merged
            .into_iter()
            .map(|(mut d, n)| {
                d.score = (d.score * (1.0 - 0.5f32.powi(n as i32))).clamp(0.0, 1.0);
                d
            })
            .collect();
        out.sort_by(|a, b| b.score.total_cmp(&a.score));
        out
    }

    /// The panel a text box lies on: the most common colour on the ring just outside it.
    /// A door plate's text nearly fills the plate, so the OCR box can reach past the
    /// plate's edges and that ring lie on the wall: where the most common colour between
    /// the glyphs (inside the box) differs from the ring's, the panel is the inside colour
    /// (seen on white plates on light walls: the wall flooded, no board found).
    fn panel_colour(&self, image: &RgbImage, b: [f32; 4]) -> Option<Panel> {
        let (w, h) = image.dimensions();
        let pad = ((b[3] - b[1]) * 0.15).max(2.0);
        let (x0, y0) = ((b[0] - pad).max(0.0) as u32, (b[1] - pad).max(0.0) as u32);
        let (x1, y1) = (
            ((b[2] + pad) as u32).min(w - 1),
            ((b[3] + pad) as u32).min(h - 1),
        );
        let mut samples: Vec<[u8; 3]> = Vec::new();
        for x in x0..=x1 {
            samples.push(image.get_pixel(x, y0).0);
            samples.push(image.get_pixel(x, y1).0);
        }
        for y in y0..=y1 {
            samples.push(image.get_pixel(x0, y).0);
            samples.push(image.get_pixel(x1, y).0);
        }
        let ring = dominant_colour(&samples, 3);
        let inside = {
            let (ix0, iy0) = (b[0].max(0.0) as u32, b[1].max(0.0) as u32);
            let (ix1, iy1) = ((b[2] as u32).min(w - 1), (b[3] as u32).min(h - 1));
            let step = ((ix1.saturating_sub(ix0)).max(iy1.saturating_sub(iy0)) / 48).max(1);
            let mut inner = Vec::new();
            for y in (iy0..=iy1).step_by(step as usize) {
                for x in (ix0..=ix1).step_by(step as usize) {
                    inner.push(image.get_pixel(x, y).0);
                }
            }
            dominant_colour(&inner, 2)
        };
        let differ =
            |a: &[f32; 3], b: &[f32; 3]| (0..3).map(|i| (a[i] - b[i]).abs()).sum::<f32>() / 3.0;
        match (ring, inside) {
            (Some(ring), Some(inside)) if differ(&ring, &inside) > self.colour_tolerance => {
                // The box overflows its panel: flood the inside colour, held to half its
                // difference from the surround so the fill stops at the panel's edge.
                let tolerance = (differ(&ring, &inside) * 0.5).min(self.colour_tolerance);
                Some(Panel {
                    colour: inside,
                    tolerance,
                    seed_inside: true,
                })
            }
            (Some(ring), _) => Some(Panel {
                colour: ring,
                tolerance: self.colour_tolerance,
                seed_inside: false,
            }),
            (None, _) => None,
        }
    }

    /// The panel around a text box: the connected region of panel-coloured pixels that
    /// touches the ring just outside the text (text strokes are holes in it, so its bounds
    /// are the board's). `None` when the region spills over three image borders (a wall or
    /// the floor, not a board) or does not reach past the text (text on a bare surface).
    fn flood(
        &self,
        image: &RgbImage,
        b: [f32; 4],
        panel: &Panel,
        labels: &mut FloodLabels,
    ) -> Option<[f32; 4]> {
        let (w, h) = image.dimensions();
        let colour = panel.colour;
        let close = |x: u32, y: u32| {
            let p = image.get_pixel(x, y).0;
            (0..3)
                .map(|i| (f32::from(p[i]) - colour[i]).abs())
                .sum::<f32>()
                / 3.0
                <= panel.tolerance
        };
        let pad = ((b[3] - b[1]) * 0.15).max(2.0);
        let (rx0, ry0) = ((b[0] - pad).max(0.0) as u32, (b[1] - pad).max(0.0) as u32);
        let (rx1, ry1) = (
            ((b[2] + pad) as u32).min(w - 1),
            ((b[3] + pad) as u32).min(h - 1),
        );
        let mut ring = Vec::new();
        for x in rx0..=rx1 {
            ring.push((x, ry0));
            ring.push((x, ry1));
        }
        for y in ry0..=ry1 {
            ring.push((rx0, y));
            ring.push((rx1, y));
        }
        if panel.seed_inside {
            // The panel shows between the glyphs: seed there too (its edge row and column
            // through the box's middle reach it whatever the letters).
            let (mx, my) = (((b[0] + b[2]) / 2.0) as u32, ((b[1] + b[3]) / 2.0) as u32);
            let (ix0, iy0) = (b[0].max(0.0) as u32, b[1].max(0.0) as u32);
            let (ix1, iy1) = ((b[2] as u32).min(w - 1), (b[3] as u32).min(h - 1));
            ring.extend((ix0..=ix1).map(|x| (x, my.min(h - 1))));
            ring.extend((iy0..=iy1).map(|y| (mx.min(w - 1), y)));
        }
        let mut bounds: Option<[u32; 4]> = None;
        for (x, y) in ring {
            if !close(x, y) {
                continue;
            }
            let component = match labels.label_at(x, y) {
                Some(c) => c,
                None => labels.fill(x, y, w, h, &close),
            };
            let c = labels.bounds[component];
            bounds = Some(match bounds {
                None => c,
                Some(a) => [
                    a[0].min(c[0]),
                    a[1].min(c[1]),
                    a[2].max(c[2]),
                    a[3].max(c[3]),
                ],
            });
        }
        let [x0, y0, x1, y1] = bounds?;
        let touched = usize::from(x0 == 0)
            + usize::from(y0 == 0)
            + usize::from(x1 + 1 >= w)
            + usize::from(y1 + 1 >= h);
        if touched >= 3 {
            return None;
        }
        let beyond =
            (b[0] - x0 as f32) + (x1 as f32 - b[2]) + (b[1] - y0 as f32) + (y1 as f32 - b[3]);
        if beyond < 2.0 {
            return None;
        }
        Some([x0 as f32, y0 as f32, (x1 + 1) as f32, (y1 + 1) as f32])
    }
}

/// The colour a text box's board is flooded with, and how close a pixel must be to it.
struct Panel {
    colour: [f32; 3],
    tolerance: f32,
    /// The box overflows its panel (a plate's text fills it): seed inside the box.
    seed_inside: bool,
}

/// The mean of the most common coarse colour bin of `samples`, where that bin holds at
/// least `1 / share_denominator` of them.
fn dominant_colour(samples: &[[u8; 3]], share_denominator: usize) -> Option<[f32; 3]> {
    let bin = |p: &[u8; 3]| (p[0] / 32, p[1] / 32, p[2] / 32);
    let mut counts: std::collections::HashMap<(u8, u8, u8), (usize, [f32; 3])> =
        std::collections::HashMap::new();
    for p in samples {
        let e = counts.entry(bin(p)).or_insert((0, [0.0; 3]));
        e.0 += 1;
        for (sum, &v) in e.1.iter_mut().zip(p) {
            *sum += f32::from(v);
        }
    }
    let (n, sum) = counts
        .into_values()
        .max_by(|a, b| a.0.cmp(&b.0).then(a.1[0].total_cmp(&b.1[0])))?;
    if n * share_denominator < samples.len() {
        return None;
    }
    Some(sum.map(|s| s / n as f32))
}

/// Connected components found so far in one frame, so lines on the same board share one
/// flood fill.
struct FloodLabels {
    width: u32,
    label: Vec<u32>,
    bounds: Vec<[u32; 4]>,
}

impl FloodLabels {
    fn new(width: u32, height: u32) -> Self {
        FloodLabels {
            width,
            label: vec![0; (width * height) as usize],
            bounds: Vec::new(),
        }
    }

    fn label_at(&self, x: u32, y: u32) -> Option<usize> {
        match self.label[(y * self.width + x) as usize] {
            0 => None,
            l => Some(l as usize - 1),
        }
    }

    /// Fills the 4-connected region of pixels where `inside` holds, from (x, y).
    fn fill(&mut self, x: u32, y: u32, w: u32, h: u32, inside: &dyn Fn(u32, u32) -> bool) -> usize {
        let id = self.bounds.len();
        let tag = id as u32 + 1;
        let mut b = [x, y, x, y];
        let mut stack = vec![(x, y)];
        self.label[(y * w + x) as usize] = tag;
        while let Some((px, py)) = stack.pop() {
            b = [b[0].min(px), b[1].min(py), b[2].max(px), b[3].max(py)];
            let mut visit = |nx: u32, ny: u32, stack: &mut Vec<(u32, u32)>| {
                let i = (ny * w + nx) as usize;
                if self.label[i] == 0 && inside(nx, ny) {
                    self.label[i] = tag;
                    stack.push((nx, ny));
                }
            };
            if px > 0 {
                visit(px - 1, py, &mut stack);
            }
            if px + 1 < w {
                visit(px + 1, py, &mut stack);
            }
            if py > 0 {
                visit(px, py - 1, &mut stack);
            }
            if py + 1 < h {
                visit(px, py + 1, &mut stack);
            }
        }
        self.bounds.push(b);
        id
    }
}

impl SignDetector for BoardDetector {
    fn name(&self) -> &'static str {
        "builtin"
    }
    fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectError> {
        let lines = self.ocr.read(image)?;
        Ok(self.grouping.boards_from_lines(image, &lines))
    }
}

fn overlaps(a: &[f32; 4], b: &[f32; 4]) -> bool {
    let inter_w = a[2].min(b[2]) - a[0].max(b[0]);
    let inter_h = a[3].min(b[3]) - a[1].max(b[1]);
    if inter_w <= 0.0 || inter_h <= 0.0 {
        return false;
    }
    let smaller = ((a[2] - a[0]) * (a[3] - a[1])).min((b[2] - b[0]) * (b[3] - b[1]));
    iou(a, b) > 0.3 || inter_w * inter_h > 0.5 * smaller
}

fn union(a: &[f32; 4], b: &[f32; 4]) -> [f32; 4] {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
}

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

/// The prompt for VLM detection: boxes in Gemini's convention.
pub const VLM_DETECTION_PROMPT: &str = "Find every navigational sign (a board with place \
names, arrows or pictograms) in the image. Answer with JSON only: {\"signs\": [{\"box_2d\": \
[ymin, xmin, ymax, xmax], \"score\": 0.0-1.0}]}, coordinates normalised to 0-1000. Use an \
empty list when there is no sign.";

/// Detection by a VLM.
#[cfg(feature = "vlm")]
pub struct VlmDetector {
    pub reader: super::vlm::VlmReader,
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
    let value = super::vlm::answer::structured_value(answer).ok_or(VlmBoxesError::NoJson)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn text_line(bounds: [f32; 4], text: &str) -> TextLine {
        let [x0, y0, x1, y1] = bounds;
        TextLine {
            quad_px: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            box_score: 0.9,
            text: text.into(),
            confidence: 0.99,
        }
    }

    /// A light wall, brighter at the top (as the renderer lights it), with a panel at
    /// `panel` and dark glyph strokes at `glyphs`.
    fn wall_with_panel(panel: [u32; 4], panel_rgb: [u8; 3], glyphs: [u32; 4]) -> RgbImage {
        RgbImage::from_fn(400, 300, |x, y| {
            let inside = |b: [u32; 4]| x >= b[0] && x < b[2] && y >= b[1] && y < b[3];
            if inside(glyphs) && (x / 4) % 2 == 0 {
                image::Rgb([20, 40, 90])
            } else if inside(panel) {
                image::Rgb(panel_rgb)
            } else {
                let v = (228.0 - 30.0 * y as f32 / 300.0) as u8;
                image::Rgb([v, v, v.saturating_sub(5)])
            }
        })
    }

    #[test]
    fn a_white_plate_on_a_light_wall_is_its_own_board_though_its_text_box_overflows_it() {
        // The OCR box reaches past the plate's top, bottom and left edge: the ring around
        // it lies on the wall.
        let image = wall_with_panel([150, 100, 290, 140], [250, 250, 250], [160, 108, 260, 132]);
        let boards = BoardGrouping::default()
            .boards_from_lines(&image, &[text_line([146.0, 96.0, 265.0, 144.0], "Library")]);
        let [board] = boards.as_slice() else {
            panic!("{boards:?}")
        };
        let want = [150.0, 100.0, 290.0, 140.0];
        for (got, want) in board.bbox.iter().zip(want) {
            assert!((got - want).abs() <= 2.0, "{:?} vs {want:?}", board.bbox);
        }
    }

    #[test]
    fn a_board_with_margins_round_its_text_is_grouped_from_the_ring_as_before() {
        // A blue board, its text well inside: the ring is on the panel.
        let image = wall_with_panel([100, 60, 300, 200], [30, 60, 150], [130, 100, 250, 130]);
        let boards = BoardGrouping::default().boards_from_lines(
            &image,
            &[text_line([126.0, 96.0, 254.0, 134.0], "Radiology")],
        );
        let [board] = boards.as_slice() else {
            panic!("{boards:?}")
        };
        assert_eq!(board.bbox, [100.0, 60.0, 300.0, 200.0]);
    }

    #[test]
    fn vlm_boxes_in_both_conventions() {
        let d = parse_vlm_boxes(
            "Here:\n```json\n{\"signs\": [{\"box_2d\": [100, 250, 500, 750], \"score\": 0.9}]}\n```",
            640,
            480,
        )
        .unwrap();
        assert_eq!(
            d,
            vec![Detection {
                bbox: [160.0, 48.0, 480.0, 240.0],
                score: 0.9
            }]
        );
        let d = parse_vlm_boxes("[{\"bbox\": [1, 2, 30, 40]}]", 640, 480).unwrap();
        assert_eq!(d[0].bbox, [1.0, 2.0, 30.0, 40.0]);
        assert!(parse_vlm_boxes("{\"signs\": []}", 640, 480)
            .unwrap()
            .is_empty());
        assert_eq!(parse_vlm_boxes("no", 640, 480), Err(VlmBoxesError::NoJson));
        assert_eq!(
            parse_vlm_boxes("{\"boxes\": 3}", 640, 480),
            Err(VlmBoxesError::NoSignsList)
        );
        assert!(matches!(
            parse_vlm_boxes("[{\"box_2d\": [1, 2]}]", 640, 480),
            Err(VlmBoxesError::BoxWithoutCorners { .. })
        ));
    }
}
