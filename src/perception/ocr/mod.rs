//! Text detection and recognition with PP-OCRv6 tiny through ONNX Runtime.
//!
//! Detection (DB): the BGR image, ImageNet-normalised, resized so both sides are multiples
//! of 32 (long side at most `max_side_px`), gives a text-probability map; it is binarised,
//! each connected blob becomes its minimum-area rectangle, scored by the mean probability
//! inside, and grown by the DB "unclip" offset (area x ratio / perimeter) to cover the
//! whole line. Recognition (CTC): each box is sampled straight from the source image into
//! a 48-pixel-high strip (one bilinear pass, no intermediate crop), strips of similar
//! width are batched and padded, and the per-step arg-max is collapsed (class 0 blank,
//! the last class a space).
//!
//! The model files (names, sources, sha256) come from `scripts/fetch_models.sh`.
//!
//! DB post-processing (the probability map to rotated boxes) is `ocr::db_boxes`.

mod db_boxes;

use db_boxes::db_boxes;
pub use db_boxes::min_area_rectangle;

use crate::onnx_runtime::{load_session, required_file, OnnxError};
use image::RgbImage;
use ort::session::Session;
use ort::value::Tensor;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

pub const DET_FILE: &str = "ppocrv6-tiny/det.onnx";
pub const REC_FILE: &str = "ppocrv6-tiny/rec.onnx";
pub const DICT_FILE: &str = "ppocrv6-tiny/dict.txt";

/// One detected line of text.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextLine {
    /// Corners in source-image pixels: top-left, top-right, bottom-right, bottom-left
    /// (reading order).
    pub quad_px: [[f32; 2]; 4],
    /// Mean text probability inside the box (detection).
    pub box_score: f32,
    pub text: String,
    /// Mean probability of the recognised characters (0 when nothing was read).
    pub confidence: f32,
}

impl TextLine {
    /// Axis-aligned bounds `[x1, y1, x2, y2]`.
    pub fn bounds_px(&self) -> [f32; 4] {
        let xs = self.quad_px.map(|p| p[0]);
        let ys = self.quad_px.map(|p| p[1]);
        [
            xs.iter().copied().fold(f32::INFINITY, f32::min),
            ys.iter().copied().fold(f32::INFINITY, f32::min),
            xs.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            ys.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        ]
    }

    /// Length of the top edge and of the left edge, in pixels.
    pub fn size_px(&self) -> (f32, f32) {
        let d = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        (
            d(self.quad_px[0], self.quad_px[1]),
            d(self.quad_px[0], self.quad_px[3]),
        )
    }
}

/// Arrow characters the recogniser's dictionary has, with the direction each shows on a
/// sign (in the sign's frame).
pub const ARROW_CHARACTERS: [(char, crate::cue::Direction); 8] = {
    use crate::cue::Direction::*;
    [
        ('↑', Straight),
        ('↖', StraightLeft),
        ('←', Left),
        ('↙', DownLeft),
        ('↓', Down),
        ('↘', DownRight),
        ('→', Right),
        ('↗', StraightRight),
    ]
};

/// Splits arrow characters off a line: the arrows' directions and the text without them.
/// OCR reads an arrow glyph next to a place name as part of the line ("← TOWER B").
pub fn split_arrows(text: &str) -> (Vec<crate::cue::Direction>, String) {
    let mut arrows = Vec::new();
    let mut rest = String::new();
    for c in text.chars() {
        match ARROW_CHARACTERS.iter().find(|(a, _)| *a == c) {
            Some((_, d)) => arrows.push(*d),
            None => rest.push(c),
        }
    }
    (
        arrows,
        rest.split_whitespace().collect::<Vec<_>>().join(" "),
    )
}

/// Tunables; the defaults follow the models' own inference settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OcrSettings {
    /// Longest side the detector sees (larger images are scaled down).
    pub max_side_px: u32,
    /// Shortest side the detector sees (smaller images are scaled up).
    pub min_side_px: u32,
    pub binary_threshold: f32,
    pub box_threshold: f32,
    pub unclip_ratio: f32,
    /// Boxes whose short side (in detector pixels) is below this are dropped.
    pub min_box_side_px: f32,
    /// Strips per recognition batch.
    pub rec_batch: usize,
}

impl Default for OcrSettings {
    fn default() -> Self {
        OcrSettings {
            max_side_px: 960,
            min_side_px: 64,
            binary_threshold: 0.3,
            box_threshold: 0.5,
            unclip_ratio: 1.6,
            min_box_side_px: 3.0,
            rec_batch: 8,
        }
    }
}

/// Milliseconds spent per stage of the last call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OcrTimings {
    pub det_ms: f64,
    pub rec_ms: f64,
}

pub struct OcrEngine {
    det: Session,
    rec: Session,
    /// Index i + 1 of the recogniser's classes; the class after the last is a space.
    dictionary: Vec<String>,
    pub settings: OcrSettings,
    pub last_timings: OcrTimings,
}

const REC_HEIGHT: u32 = 48;
const REC_MAX_WIDTH: u32 = 3200;

impl OcrEngine {
    /// Loads the models from `models_dir` (see [`crate::onnx_runtime::models_dir`]), with
    /// `$SIGNNAV_OCR_THREADS` (default 2) intra-op threads per model.
    pub fn load(models_dir: &Path) -> Result<OcrEngine, OnnxError> {
        let threads = std::env::var("SIGNNAV_OCR_THREADS")
            .ok()
            .and_then(|v| v.parse().ok())
            // Both cores: detection is a third faster with two threads than with one.
            .unwrap_or(2);
        Self::load_with_threads(models_dir, threads)
    }

    /// Whether every file the OCR needs (the runtime and the three model files) is in
    /// `models_dir`: checked before a command's work, so a missing model is bad input
    /// said up front, not a failure found later.
    pub fn check_files(models_dir: &Path) -> Result<(), OnnxError> {
        required_file(
            models_dir,
            crate::onnx_runtime::RUNTIME_FILE,
            "the ONNX Runtime library",
        )?;
        required_file(models_dir, DET_FILE, "the PP-OCRv6 tiny detector")?;
        required_file(models_dir, REC_FILE, "the PP-OCRv6 tiny recogniser")?;
        required_file(models_dir, DICT_FILE, "the PP-OCRv6 tiny dictionary")?;
        Ok(())
    }

    /// Like [`OcrEngine::load`] with `threads` intra-op threads per model.
    pub fn load_with_threads(models_dir: &Path, threads: usize) -> Result<OcrEngine, OnnxError> {
        let det = required_file(models_dir, DET_FILE, "the PP-OCRv6 tiny detector")?;
        let rec = required_file(models_dir, REC_FILE, "the PP-OCRv6 tiny recogniser")?;
        let dict = required_file(models_dir, DICT_FILE, "the PP-OCRv6 tiny dictionary")?;
        let text = std::fs::read_to_string(&dict).map_err(|e| OnnxError::Model {
            model: dict.display().to_string(),
            reason: e.to_string(),
        })?;
        // CRLF lines; a trailing empty line is not a character.
        let dictionary: Vec<String> = text
            .split('\n')
            .map(|l| l.strip_suffix('\r').unwrap_or(l).to_string())
            .collect::<Vec<_>>();
        let dictionary = match dictionary.split_last() {
            Some((last, rest)) if last.is_empty() => rest.to_vec(),
            _ => dictionary,
        };
        Ok(OcrEngine {
            det: load_session(models_dir, &det, threads)?,
            rec: load_session(models_dir, &rec, threads)?,
            dictionary,
            settings: OcrSettings::default(),
            last_timings: OcrTimings::default(),
        })
    }

    /// Detects and reads every line of text.
    pub fn read(&mut self, image: &RgbImage) -> Result<Vec<TextLine>, OnnxError> {
        let mut lines = self.detect(image)?;
        let started = Instant::now();
        let quads: Vec<[[f32; 2]; 4]> = lines.iter().map(|l| l.quad_px).collect();
        let reads = self.recognize(image, &quads)?;
        for (line, (text, confidence)) in lines.iter_mut().zip(reads) {
            line.text = text;
            line.confidence = confidence;
        }
        self.last_timings.rec_ms = started.elapsed().as_secs_f64() * 1e3;
        Ok(lines)
    }

    /// Text boxes only (text left empty), in reading order.
    pub fn detect(&mut self, image: &RgbImage) -> Result<Vec<TextLine>, OnnxError> {
        let started = Instant::now();
        let (w, h) = image.dimensions();
        if w < 4 || h < 4 {
            self.last_timings = OcrTimings::default();
            return Ok(Vec::new());
        }
        let (dw, dh) = detector_size(w, h, &self.settings);
        let resized;
        let input = if (dw, dh) == (w, h) {
            image
        } else {
            resized = image::imageops::resize(image, dw, dh, image::imageops::FilterType::Triangle);
            &resized
        };
        // BGR, (v/255 - mean)/std per channel in BGR order, as the model was trained.
        const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
        const STD: [f32; 3] = [0.229, 0.224, 0.225];
        let plane = (dw * dh) as usize;
        let mut data = vec![0f32; 3 * plane];
        for (i, p) in input.pixels().enumerate() {
            let bgr = [p.0[2], p.0[1], p.0[0]];
            for c in 0..3 {
                data[c * plane + i] = (f32::from(bgr[c]) / 255.0 - MEAN[c]) / STD[c];
            }
        }
        let tensor = Tensor::from_array(([1usize, 3, dh as usize, dw as usize], data))
            .map_err(|e| OnnxError::Runtime(e.to_string()))?;
        let outputs = self
            .det
            .run(ort::inputs!["x" => tensor])
            .map_err(|e| OnnxError::Runtime(e.to_string()))?;
        let (shape, prob) = outputs[0]
            .try_extract_tensor::<f32>()
            .map_err(|e| OnnxError::Runtime(e.to_string()))?;
        if prob.len() != plane {
            return Err(OnnxError::Runtime(format!(
                "detector output {shape:?} for a {dw}x{dh} input"
            )));
        }
        let (sx, sy) = (w as f32 / dw as f32, h as f32 / dh as f32);
        let mut lines: Vec<TextLine> = db_boxes(prob, dw, dh, &self.settings)
            .into_iter()
            .map(|(quad, score)| TextLine {
                quad_px: quad.map(|[x, y]| {
                    [
                        (x * sx).clamp(0.0, w as f32 - 1.0),
                        (y * sy).clamp(0.0, h as f32 - 1.0),
                    ]
                }),
                box_score: score,
                text: String::new(),
                confidence: 0.0,
            })
            .collect();
        // Reading order: rows top to bottom (boxes whose centres are within half a line
        // height count as one row), then left to right.
        sort_lines_in_reading_order(&mut lines);
        self.last_timings = OcrTimings {
            det_ms: started.elapsed().as_secs_f64() * 1e3,
            rec_ms: 0.0,
        };
        Ok(lines)
    }

    /// Reads the text in each quadrilateral (corners in reading order), batched.
    pub fn recognize(
        &mut self,
        image: &RgbImage,
        quads: &[[[f32; 2]; 4]],
    ) -> Result<Vec<(String, f32)>, OnnxError> {
        let mut results = vec![(String::new(), 0.0f32); quads.len()];
        // Batch strips of similar aspect ratio so little of each batch is padding.
        let mut order: Vec<(usize, u32)> = quads
            .iter()
            .enumerate()
            .map(|(i, q)| (i, strip_width(q)))
            .collect();
        order.sort_by_key(|&(_, w)| w);
        for batch in order.chunks(self.settings.rec_batch.max(1)) {
            let width = batch.iter().map(|&(_, w)| w).max().unwrap_or(16);
            let n = batch.len();
            let plane = (REC_HEIGHT * width) as usize;
            // Zero is mid-grey after normalisation: the padding the model was trained with.
            let mut data = vec![0f32; n * 3 * plane];
            for (b, &(index, w)) in batch.iter().enumerate() {
                sample_strip(
                    image,
                    &quads[index],
                    w,
                    width,
                    &mut data[b * 3 * plane..(b + 1) * 3 * plane],
                );
            }
            let tensor = Tensor::from_array(([n, 3, REC_HEIGHT as usize, width as usize], data))
                .map_err(|e| OnnxError::Runtime(e.to_string()))?;
            let outputs = self
                .rec
                .run(ort::inputs!["x" => tensor])
                .map_err(|e| OnnxError::Runtime(e.to_string()))?;
            let (shape, probs) = outputs[0]
                .try_extract_tensor::<f32>()
                .map_err(|e| OnnxError::Runtime(e.to_string()))?;
            if shape.len() != 3 || shape[0] as usize != n {
                return Err(OnnxError::Runtime(format!("recogniser output {shape:?}")));
            }
            let (steps, classes) = (shape[1] as usize, shape[2] as usize);
            for (b, &(index, _)) in batch.iter().enumerate() {
                let rows = &probs[b * steps * classes..(b + 1) * steps * classes];
                results[index] = ctc_decode(&self.dictionary, rows, classes);
            }
        }
        Ok(results)
    }
}

/// Greedy CTC: arg-max per step, repeats collapsed, blanks (class 0) dropped.
fn ctc_decode(dictionary: &[String], rows: &[f32], classes: usize) -> (String, f32) {
    let mut text = String::new();
    let mut confidence_sum = 0.0f32;
    let mut kept = 0usize;
    let mut previous = 0usize;
    for row in rows.chunks(classes) {
        let (best, p) = row
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0usize, f32::MIN),
                |acc, (i, p)| if p > acc.1 { (i, p) } else { acc },
            );
        if best != 0 && best != previous {
            match dictionary.get(best - 1) {
                Some(c) => text.push_str(c),
                None => text.push(' '),
            }
            confidence_sum += p;
            kept += 1;
        }
        previous = best;
    }
    let text = text.trim().to_string();
    let confidence = if kept == 0 {
        0.0
    } else {
        confidence_sum / kept as f32
    };
    (text, confidence)
}

/// The detector's input size for a `w` x `h` image: long side capped, short side raised,
/// both rounded to multiples of 32.
pub fn detector_size(w: u32, h: u32, settings: &OcrSettings) -> (u32, u32) {
    let (wf, hf) = (w as f32, h as f32);
    let mut scale = 1.0f32;
    if wf.max(hf) > settings.max_side_px as f32 {
        scale = settings.max_side_px as f32 / wf.max(hf);
    }
    if wf.min(hf) * scale < settings.min_side_px as f32 {
        scale = settings.min_side_px as f32 / wf.min(hf);
    }
    let round = |v: f32| (((v / 32.0).round() as u32).max(1)) * 32;
    (round(wf * scale), round(hf * scale))
}

/// Width of the 48-high strip for a box, keeping its aspect ratio.
/// The width (pixels) of the recogniser's strip for a line's quad: its length at the
/// recogniser's height.
pub(crate) fn strip_width(q: &[[f32; 2]; 4]) -> u32 {
    let d = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (w, h) = (d(q[0], q[1]), d(q[0], q[3]).max(1.0));
    ((REC_HEIGHT as f32 * w / h).ceil() as u32).clamp(16, REC_MAX_WIDTH)
}

/// Samples the quad into `out` (3 planes of 48 x `padded` floats, BGR, v/127.5 - 1),
/// filling the first `w` columns.
fn sample_strip(image: &RgbImage, q: &[[f32; 2]; 4], w: u32, padded: u32, out: &mut [f32]) {
    let (iw, ih) = image.dimensions();
    let plane = (REC_HEIGHT * padded) as usize;
    let raw = image.as_raw();
    for v in 0..REC_HEIGHT {
        let fv = (v as f32 + 0.5) / REC_HEIGHT as f32;
        // Left and right edges of this row of the quad.
        let left = [
            q[0][0] + fv * (q[3][0] - q[0][0]),
            q[0][1] + fv * (q[3][1] - q[0][1]),
        ];
        let right = [
            q[1][0] + fv * (q[2][0] - q[1][0]),
            q[1][1] + fv * (q[2][1] - q[1][1]),
        ];
        for u in 0..w {
            let fu = (u as f32 + 0.5) / w as f32;
            let x = (left[0] + fu * (right[0] - left[0]) - 0.5).clamp(0.0, iw as f32 - 1.0);
            let y = (left[1] + fu * (right[1] - left[1]) - 0.5).clamp(0.0, ih as f32 - 1.0);
            let (x0, y0) = (x.floor() as u32, y.floor() as u32);
            let (x1, y1) = ((x0 + 1).min(iw - 1), (y0 + 1).min(ih - 1));
            let (ax, ay) = (x - x0 as f32, y - y0 as f32);
            let px = |xx: u32, yy: u32, c: usize| f32::from(raw[((yy * iw + xx) * 3) as usize + c]);
            for (plane_index, c) in [2usize, 1, 0].into_iter().enumerate() {
                let top = px(x0, y0, c) * (1.0 - ax) + px(x1, y0, c) * ax;
                let bottom = px(x0, y1, c) * (1.0 - ax) + px(x1, y1, c) * ax;
                let value = top * (1.0 - ay) + bottom * ay;
                out[plane_index * plane + (v * padded + u) as usize] = value / 127.5 - 1.0;
            }
        }
    }
}

/// Puts lines in reading order: rows top to bottom, left to right within a row. A line
/// joins the row being built when its centre is within half a line height of the row's
/// first line. Rows are formed first and then sorted, because "in the same row" is not
/// transitive: used inside one comparison it is no total order, and sorting by it can
/// panic on the frames where it matters.
pub fn sort_lines_in_reading_order(lines: &mut Vec<TextLine>) {
    let centre = |l: &TextLine| {
        let b = l.bounds_px();
        ((b[1] + b[3]) / 2.0, (b[3] - b[1]).max(0.0), b[0])
    };
    let mut by_height: Vec<TextLine> = std::mem::take(lines);
    by_height.sort_by(|a, b| centre(a).0.total_cmp(&centre(b).0));
    let mut rows: Vec<Vec<TextLine>> = Vec::new();
    for line in by_height {
        let (y, h, _) = centre(&line);
        match rows.last_mut() {
            Some(row)
                if {
                    let (ry, rh, _) = centre(&row[0]);
                    (y - ry).abs() < 0.5 * h.min(rh)
                } =>
            {
                row.push(line)
            }
            _ => rows.push(vec![line]),
        }
    }
    for mut row in rows {
        row.sort_by(|a, b| centre(a).2.total_cmp(&centre(b).2));
        lines.extend(row);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detector_sizes_are_multiples_of_32_within_limits() {
        let s = OcrSettings::default();
        assert_eq!(detector_size(640, 480, &s), (640, 480));
        let (w, h) = detector_size(1900, 230, &s);
        assert_eq!((w % 32, h % 32), (0, 0));
        assert!(w <= 960 + 32 && h >= 96, "{w}x{h}");
        let (w, h) = detector_size(40, 20, &s);
        assert!(h >= 64 && w >= 128, "{w}x{h}");
    }
}
