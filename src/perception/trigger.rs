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
        }
    }
}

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
    /// Regions recognised this frame, and regions whose read was re-used.
    pub recognized_regions: usize,
    pub reused_regions: usize,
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
        self.memory = lines
            .iter()
            .zip(&thumbnails)
            .filter(|(l, _)| !l.text.is_empty() || l.confidence > 0.0)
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
            lines,
            legible_chars,
            places_seen,
            det_ms,
            rec_ms,
            total_ms: started.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// A 32x8 grey picture of the region, to tell whether it changed.
fn thumbnail(image: &RgbImage, q: &[[f32; 2]; 4]) -> [u8; THUMB_W * THUMB_H] {
    let (w, h) = image.dimensions();
    let mut out = [0u8; THUMB_W * THUMB_H];
    for v in 0..THUMB_H {
        let fv = (v as f32 + 0.5) / THUMB_H as f32;
        for u in 0..THUMB_W {
            let fu = (u as f32 + 0.5) / THUMB_W as f32;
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
            out[v * THUMB_W + u] =
                ((u16::from(p[0]) * 77 + u16::from(p[1]) * 150 + u16::from(p[2]) * 29) >> 8) as u8;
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
