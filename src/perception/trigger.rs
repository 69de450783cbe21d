//! The sign trigger: decides per camera frame whether the expensive detector and parser
//! should run, as the paper's robot does with a fast OCR filter. A frame fires when it has
//! enough legible text, or when a line fuzzy-matches a known place name.
//!
//! Speed: text detection runs on every frame (about 10-30 ms at 640x480 here);
//! recognition, the costly half, runs only on text regions that are new or changed since
//! the previous frame (same place, same look: IoU and a small grey thumbnail), batched.
//! In a video, most frames re-use most of their reads.

use super::ocr::{OcrEngine, TextLine};
use crate::cue::place_name_similarity;
use crate::onnx_runtime::OnnxError;
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::time::Instant;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TriggerSettings {
    /// A line counts as legible at this recognition confidence or more.
    pub min_confidence: f32,
    /// Letters and digits in legible lines needed to fire without a place match.
    pub min_legible_chars: usize,
    /// Lines shorter than this (pixels) are too small to be worth reading.
    pub min_line_height_px: f32,
    /// Fuzzy score (`cue::place_name_similarity`) for a line to name a known place.
    pub place_match_threshold: f64,
    /// A region is the same as last frame's at this IoU or more...
    pub reuse_iou: f32,
    /// ...and a mean thumbnail difference (grey levels) at most this.
    pub reuse_max_difference: f32,
    /// For a camera stream: the most recogniser strip (pixels wide at the recogniser's
    /// height) read in one frame, the tallest new lines first, the rest left for the
    /// next frames (at least one line is read a frame). Recognition costs about its
    /// strips' width, so this bounds a frame's latency when a board full of new lines
    /// comes into view. `None` (the default, for still images) reads every line.
    pub max_strip_px_per_frame: Option<u32>,
}

impl Default for TriggerSettings {
    fn default() -> Self {
        TriggerSettings {
            min_confidence: 0.8,
            min_legible_chars: 4,
            min_line_height_px: 8.0,
            place_match_threshold: 0.75,
            reuse_iou: 0.5,
            reuse_max_difference: 16.0,
            max_strip_px_per_frame: None,
        }
    }
}

/// [`TriggerSettings::max_strip_px_per_frame`] of a camera stream
/// ([`SignTrigger::streaming`]): on this project's 2-core machine
/// recognition takes about 20 ms for this much strip, which with detection keeps a
/// frame near 50 ms at worst (`signnav trigger-bench`).
pub const MAX_STRIP_PX_PER_FRAME: u32 = 1200;

/// A known place seen in the frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaceSeen {
    pub place: String,
    /// The text it was read in.
    pub text: String,
    pub score: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TriggerDecision {
    pub fire: bool,
    pub reason: String,
    /// Every text line found (legible or not).
    pub lines: Vec<TextLine>,
    pub legible_chars: usize,
    pub places_seen: Vec<PlaceSeen>,
    /// Regions recognised this frame, regions whose read was re-used, and new regions
    /// left for a later frame by the recognition budget.
    pub recognized_regions: usize,
    pub reused_regions: usize,
    pub deferred_regions: usize,
    pub det_ms: f64,
    pub rec_ms: f64,
    pub total_ms: f64,
}

struct Remembered {
    bounds: [f32; 4],
    thumbnail: [u8; THUMB_W * THUMB_H],
    text: String,
    confidence: f32,
}

const THUMB_W: usize = 32;
const THUMB_H: usize = 8;

/// The widest (and tallest) a frame is scaled to for the trigger: bounds the memory and
/// time of a call whatever width is asked for.
pub const MAX_TRIGGER_WIDTH_PX: u32 = 4096;

pub struct SignTrigger {
    ocr: OcrEngine,
    known_places: Vec<String>,
    pub settings: TriggerSettings,
    memory: Vec<Remembered>,
}

impl SignTrigger {
    pub fn new(ocr: OcrEngine, known_places: Vec<String>) -> Self {
        SignTrigger {
            ocr,
            known_places,
            settings: TriggerSettings::default(),
            memory: Vec::new(),
        }
    }

    /// The trigger for a camera stream: recognition within
    /// [`MAX_STRIP_PX_PER_FRAME`] a frame, new lines past it read in the next frames.
    pub fn streaming(mut self) -> Self {
        self.settings.max_strip_px_per_frame = Some(MAX_STRIP_PX_PER_FRAME);
        self
    }

    /// Forgets the previous frame (call on a camera jump).
    pub fn reset(&mut self) {
        self.memory.clear();
    }

    /// [`SignTrigger::decide`] on the frame scaled down to at most `max_width_px` wide,
    /// with the lines' corners given back in the frame's own pixels: the trigger's cost
    /// stays that of a 640-pixel frame however fine the camera, while the crops that are
    /// read come from the full frame.
    pub fn decide_at_most(
        &mut self,
        frame: &RgbImage,
        max_width_px: u32,
    ) -> Result<TriggerDecision, OnnxError> {
        if frame.width() <= max_width_px.max(1) {
            return self.decide(frame);
        }
        self.decide_at_width(frame, max_width_px)
    }

    /// [`SignTrigger::decide`] on the frame scaled (down or up) to `width_px` wide, with
    /// the lines' corners given back in the frame's own pixels. Scaled up, a small board
    /// a coarse camera sees from a few metres has lines thick enough for the detector
    /// (a robot standing still to read can afford it). Call [`SignTrigger::reset`] when
    /// switching scales: remembered regions are in the scaled frame's pixels.
    pub fn decide_at_width(
        &mut self,
        frame: &RgbImage,
        width_px: u32,
    ) -> Result<TriggerDecision, OnnxError> {
        let (w, h) = frame.dimensions();
        let width_px = width_px.clamp(1, MAX_TRIGGER_WIDTH_PX);
        if w == width_px || w == 0 || h == 0 {
            return self.decide(frame);
        }
        let scale = w as f32 / width_px as f32;
        let scaled_h = ((h as f32 / scale).round() as u32).clamp(1, MAX_TRIGGER_WIDTH_PX);
        let filter = if width_px < w {
            image::imageops::FilterType::Triangle
        } else {
            image::imageops::FilterType::CatmullRom
        };
        let scaled = image::imageops::resize(frame, width_px, scaled_h, filter);
        let mut decision = self.decide(&scaled)?;
        let (sx, sy) = (
            w as f32 / scaled.width() as f32,
            h as f32 / scaled.height() as f32,
        );
        for line in &mut decision.lines {
            for corner in &mut line.quad_px {
                corner[0] = (corner[0] * sx).clamp(0.0, w as f32 - 1.0);
                corner[1] = (corner[1] * sy).clamp(0.0, h as f32 - 1.0);
            }
        }
        Ok(decision)
    }

    pub fn decide(&mut self, frame: &RgbImage) -> Result<TriggerDecision, OnnxError> {
        let started = Instant::now();
        let mut lines = self.ocr.detect(frame)?;
        let det_ms = self.ocr.last_timings.det_ms;
        let rec_started = Instant::now();
        let s = self.settings.clone();
        let thumbnails: Vec<[u8; THUMB_W * THUMB_H]> =
            lines.iter().map(|l| thumbnail(frame, &l.quad_px)).collect();
        let mut to_read = Vec::new();
        let mut reused = 0;
        for (i, line) in lines.iter_mut().enumerate() {
            if line.size_px().1 < s.min_line_height_px {
                continue;
            }
            let bounds = line.bounds_px();
            let previous = self.memory.iter().find(|m| {
                iou(&m.bounds, &bounds) >= s.reuse_iou
                    && difference(&m.thumbnail, &thumbnails[i]) <= s.reuse_max_difference
            });
            match previous {
                Some(m) => {
                    line.text = m.text.clone();
                    line.confidence = m.confidence;
                    reused += 1;
                }
                None => to_read.push(i),
            }
        }
        let deferred = match s.max_strip_px_per_frame {
            Some(max_strip_px) => within_budget(&lines, &mut to_read, max_strip_px),
            None => 0,
        };
        let quads: Vec<_> = to_read.iter().map(|&i| lines[i].quad_px).collect();
        let reads = if quads.is_empty() {
            Vec::new()
        } else {
            self.ocr.recognize(frame, &quads)?
        };
        for (&i, (text, confidence)) in to_read.iter().zip(reads) {
            lines[i].text = text;
            lines[i].confidence = confidence;
        }
        let rec_ms = if quads.is_empty() {
            0.0
        } else {
            rec_started.elapsed().as_secs_f64() * 1e3
        };
        // Every region read or re-used is remembered, an empty read too: a region that
        // reads as nothing costs a recognition every frame otherwise.
        let read: Vec<bool> = (0..lines.len())
            .map(|i| to_read.contains(&i) || !lines[i].text.is_empty() || lines[i].confidence > 0.0)
            .collect();
        self.memory = lines
            .iter()
            .zip(&thumbnails)
            .zip(&read)
            .filter(|(_, &read)| read)
            .map(|(lt, _)| lt)
            .map(|(l, t)| Remembered {
                bounds: l.bounds_px(),
                thumbnail: *t,
                text: l.text.clone(),
                confidence: l.confidence,
            })
            .collect();
        let legible: Vec<&TextLine> = lines
            .iter()
            .filter(|l| l.confidence >= s.min_confidence)
            .collect();
        let legible_chars = legible
            .iter()
            .map(|l| l.text.chars().filter(|c| c.is_alphanumeric()).count())
            .sum();
        let mut places_seen: Vec<PlaceSeen> = Vec::new();
        for line in &legible {
            for place in &self.known_places {
                let score = place_name_similarity(&line.text, place);
                if score >= s.place_match_threshold
                    && !places_seen.iter().any(|p| &p.place == place)
                {
                    places_seen.push(PlaceSeen {
                        place: place.clone(),
                        text: line.text.clone(),
                        score,
                    });
                }
            }
        }
        let (fire, reason) = if !places_seen.is_empty() {
            (
                true,
                format!(
                    "known places: {}",
                    places_seen
                        .iter()
                        .map(|p| p.place.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        } else if legible_chars >= s.min_legible_chars {
            (true, format!("{legible_chars} legible characters"))
        } else {
            (
                false,
                format!(
                    "{legible_chars} legible characters (fewer than {})",
                    s.min_legible_chars
                ),
            )
        };
        Ok(TriggerDecision {
            fire,
            reason,
            recognized_regions: quads.len(),
            reused_regions: reused,
            deferred_regions: deferred,
            lines,
            legible_chars,
            places_seen,
            det_ms,
            rec_ms,
            total_ms: started.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// Keeps in `to_read` the tallest lines whose recogniser strips fit `max_strip_px` (at
/// least one), in their reading order, and says how many were left out.
fn within_budget(lines: &[TextLine], to_read: &mut Vec<usize>, max_strip_px: u32) -> usize {
    let mut by_height = to_read.clone();
    by_height.sort_by(|&a, &b| lines[b].size_px().1.total_cmp(&lines[a].size_px().1));
    let mut spent_px = 0u32;
    let mut kept = Vec::with_capacity(to_read.len());
    for i in by_height {
        let strip_px = super::ocr::strip_width(&lines[i].quad_px);
        if kept.is_empty() || spent_px.saturating_add(strip_px) <= max_strip_px {
            spent_px = spent_px.saturating_add(strip_px);
            kept.push(i);
        }
    }
    kept.sort_unstable();
    let deferred = to_read.len() - kept.len();
    *to_read = kept;
    deferred
}

/// A 32x8 grey picture of the region, to tell whether it changed: each cell the mean
/// of 3x3 samples across it, so a line a pixel or two off (a camera that moved) looks
/// the same, where one sample a cell would land on a stroke or beside it.
fn thumbnail(image: &RgbImage, q: &[[f32; 2]; 4]) -> [u8; THUMB_W * THUMB_H] {
    const SUB: usize = 3;
    let (w, h) = image.dimensions();
    let mut out = [0u8; THUMB_W * THUMB_H];
    let at = |fu: f32, fv: f32| -> u32 {
        let top = [
            q[0][0] + fu * (q[1][0] - q[0][0]),
            q[0][1] + fu * (q[1][1] - q[0][1]),
        ];
        let bottom = [
            q[3][0] + fu * (q[2][0] - q[3][0]),
            q[3][1] + fu * (q[2][1] - q[3][1]),
        ];
        let x = (top[0] + fv * (bottom[0] - top[0])).clamp(0.0, w as f32 - 1.0) as u32;
        let y = (top[1] + fv * (bottom[1] - top[1])).clamp(0.0, h as f32 - 1.0) as u32;
        let p = image.get_pixel(x, y).0;
        (u32::from(p[0]) * 77 + u32::from(p[1]) * 150 + u32::from(p[2]) * 29) >> 8
    };
    for v in 0..THUMB_H {
        for u in 0..THUMB_W {
            let mut sum = 0u32;
            for sv in 0..SUB {
                let fv = (v as f32 + (sv as f32 + 0.5) / SUB as f32) / THUMB_H as f32;
                for su in 0..SUB {
                    let fu = (u as f32 + (su as f32 + 0.5) / SUB as f32) / THUMB_W as f32;
                    sum += at(fu, fv);
                }
            }
            out[v * THUMB_W + u] = (sum / (SUB * SUB) as u32) as u8;
        }
    }
    out
}

fn difference(a: &[u8], b: &[u8]) -> f32 {
    let sum: u32 = a
        .iter()
        .zip(b)
        .map(|(x, y)| u32::from(x.abs_diff(*y)))
        .sum();
    sum as f32 / a.len().max(1) as f32
}

/// Intersection over union of two `[x1, y1, x2, y2]` boxes.
pub fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = w * h;
    let union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter;
    if union <= 0.0 {
        0.0
    } else {
        inter / union
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(x_px: f32, y_px: f32, w_px: f32, h_px: f32) -> TextLine {
        TextLine {
            quad_px: [
                [x_px, y_px],
                [x_px + w_px, y_px],
                [x_px + w_px, y_px + h_px],
                [x_px, y_px + h_px],
            ],
            box_score: 1.0,
            text: String::new(),
            confidence: 0.0,
        }
    }

    #[test]
    fn the_budget_reads_the_tallest_lines_that_fit_in_reading_order() {
        // Strips at 48 px high: 480, 240, 960 and 96 px wide.
        let lines = vec![
            line(0.0, 0.0, 100.0, 10.0),
            line(0.0, 20.0, 100.0, 20.0),
            line(0.0, 50.0, 200.0, 10.0),
            line(0.0, 70.0, 40.0, 20.0),
        ];
        let mut to_read = vec![0, 1, 2, 3];
        let deferred = within_budget(&lines, &mut to_read, 900);
        // Tallest first (1, 3: 336 px), then line 0 (816 px); line 2 does not fit.
        assert_eq!(to_read, vec![0, 1, 3]);
        assert_eq!(deferred, 1);
        // However small the budget, one line (the tallest) is read.
        let mut to_read = vec![0, 2];
        assert_eq!(within_budget(&lines, &mut to_read, 1), 1);
        assert_eq!(to_read, vec![0]);
        let mut none: Vec<usize> = Vec::new();
        assert_eq!(within_budget(&lines, &mut none, 1), 0);
        assert!(none.is_empty());
    }
}
