//! Offline sign reading: a sign crop to cues (`place -> directions`, places the sign
//! stands at, symbols) on the robot's CPU, with no network. Text comes from the OCR engine
//! (PP-OCRv6 tiny); arrows and pictograms from their shapes ([`arrows`], [`symbols`]) among
//! the crop's marks ([`marks`]); the layout rules here pair them:
//!
//! 1. **Same row**: an arrow beside a line (before or after it, nothing between them)
//!    governs it; a big arrow spanning several lines governs each of them.
//! 2. **Heading**: a line with no arrow on its row takes the nearest arrow above it in the
//!    same panel that is on no line's row and overlaps it sideways (an arrow heading a
//!    column or a group).
//! 3. **Panels**: rules 1 and 2 look only within one panel; divider lines and header
//!    bands split the background into panels.
//! 4. **Translations**: a smaller line right under a line, starting where it starts, is
//!    the same place in another language, and no cue of its own.
//! 5. **Places at the sign**: a line that no arrow governs is where the sign stands
//!    (`locational`), as a header "TOWER B" is.
//! 6. **Shared arrow**: a panel's one arrow standing beside a stack of its lines (none of
//!    them with an arrow of its own, no gap wider than a line, headers left out) governs
//!    the whole stack, however tall: a split-panel board's one big arrow per group.
//!
//! Which marks are arrows and pictograms is [`figures`]; rules 1 and 2 are [`governing`],
//! rule 6 [`shared_arrow`]; rules 3-5 and the cues' assembly are here.

pub(crate) mod arrows;
mod figures;
mod governing;
pub(crate) mod marks;
mod range_text;
mod shaft;
mod shared_arrow;
pub(crate) mod symbols;
mod tiles;

use crate::board_drawing::Pictogram;
use crate::cue::{Cue, Direction, Directions, Label};
use crate::perception::ocr::{split_arrows, OcrEngine, TextLine};
use image::RgbImage;
use marks::MarkMap;
use serde::Serialize;

/// One cue read, with where it was seen.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReadCue {
    #[serde(flatten)]
    pub cue: Cue,
    /// 0..1: the text's (or pictogram's) confidence times the arrows'.
    pub confidence: f32,
    /// The text line's or the pictogram's box, `[x1, y1, x2, y2]` pixels.
    pub box_px: [f32; 4],
    /// Boxes of the arrows that gave the direction (none for `locational`).
    pub arrow_boxes_px: Vec<[f32; 4]>,
}

/// Everything read from one crop.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SignReadout {
    pub cues: Vec<ReadCue>,
    /// Lines dropped as translations of the line above them.
    pub translations: Vec<String>,
    pub ocr_ms: f64,
    pub layout_ms: f64,
}

/// The offline reader: the OCR engine plus the layout rules.
pub struct OfflineSignReader {
    ocr: OcrEngine,
    /// Places of the floor plan: readings close to one of them are snapped to it.
    known_places: Vec<String>,
}

/// The longest crop side the reader works on (larger crops are scaled down first).
pub const MAX_CROP_SIDE_PX: u32 = 1600;

/// The long side a crop shorter than [`UPSCALE_BELOW_PX`] is scaled up to before it is
/// read (at most [`MAX_UPSCALE`] times). On 500 generated signs of a held-out seed shrunk
/// to 300 px (as a 1280 px camera sees a board from its viewpoint 2.7 m away), signs
/// fully right went from 58.0% to 71.6% and direction accuracy from 85.9% to 94.8%.
pub const MIN_CROP_SIDE_PX: u32 = 600;
/// Crops at least this long are read as they are (a small scaling gains nothing).
const UPSCALE_BELOW_PX: u32 = 480;
const MAX_UPSCALE: f32 = 3.0;

/// A reading this close to a known place (cue::place_name_similarity) is taken as it.
pub const SNAP_SIMILARITY: f64 = 0.8;

impl OfflineSignReader {
    pub fn new(ocr: OcrEngine, known_places: Vec<String>) -> OfflineSignReader {
        OfflineSignReader { ocr, known_places }
    }

    pub fn set_known_places(&mut self, known_places: Vec<String>) {
        self.known_places = known_places;
    }

    pub fn read(&mut self, crop: &RgbImage) -> Result<SignReadout, crate::onnx_runtime::OnnxError> {
        // The marks take 4 bytes a pixel: a photo of any size is read at most
        // MAX_CROP_SIDE_PX on its long side, and the boxes given back in its pixels.
        // A small crop (a board read from a few metres) is read scaled up to
        // MIN_CROP_SIDE_PX: its arrows, a dozen pixels across, lose their shape to the
        // marks' thresholds and one-pixel tolerances otherwise.
        let long_side = crop.width().max(crop.height());
        let k = if long_side > MAX_CROP_SIDE_PX {
            MAX_CROP_SIDE_PX as f32 / long_side as f32
        } else if (16..UPSCALE_BELOW_PX).contains(&long_side) {
            (MIN_CROP_SIDE_PX as f32 / long_side as f32).min(MAX_UPSCALE)
        } else {
            1.0
        };
        if k != 1.0 {
            let (w, h) = (
                ((crop.width() as f32 * k).round() as u32).max(1),
                ((crop.height() as f32 * k).round() as u32).max(1),
            );
            let filter = if k < 1.0 {
                image::imageops::FilterType::Triangle
            } else {
                image::imageops::FilterType::CatmullRom
            };
            let scaled = image::imageops::resize(crop, w, h, filter);
            let mut out = self.read_at_scale(&scaled)?;
            for c in &mut out.cues {
                c.box_px = c.box_px.map(|v| v / k);
                for b in &mut c.arrow_boxes_px {
                    *b = b.map(|v| v / k);
                }
            }
            return Ok(out);
        }
        self.read_at_scale(crop)
    }

    fn read_at_scale(
        &mut self,
        crop: &RgbImage,
    ) -> Result<SignReadout, crate::onnx_runtime::OnnxError> {
        let started = std::time::Instant::now();
        let map = MarkMap::of(crop);
        // Text boxes first, split where the marks in them leave a gap wider than any word
        // space (two columns' lines merged into one box), then read.
        let mut lines: Vec<TextLine> = self
            .ocr
            .detect(crop)?
            .iter()
            .flat_map(|l| split_at_gaps(&map, l))
            .collect();
        let quads: Vec<[[f32; 2]; 4]> = lines.iter().map(|l| l.quad_px).collect();
        for (line, (text, confidence)) in lines.iter_mut().zip(self.ocr.recognize(crop, &quads)?) {
            line.text = text;
            line.confidence = confidence;
        }
        let ocr_ms = started.elapsed().as_secs_f64() * 1e3;
        let mut out = read_layout_with(crop, &map, &lines, &self.known_places);
        out.ocr_ms = ocr_ms;
        Ok(out)
    }
}

#[derive(Clone, Debug)]
struct TextItem {
    text: String,
    confidence: f32,
    bbox: [f32; 4],
    /// Arrow characters the recogniser read in the line.
    char_arrows: Vec<Direction>,
}

#[derive(Clone, Debug)]
enum Figure {
    Text(TextItem),
    Symbol(Pictogram, f32),
}

#[derive(Clone, Debug)]
struct Item {
    figure: Figure,
    bbox: [f32; 4],
    panel: u32,
}

#[derive(Clone, Debug)]
struct ArrowItem {
    direction: Direction,
    confidence: f32,
    bbox: [f32; 4],
    panel: u32,
    on_a_row: bool,
}

impl ArrowItem {
    fn new(direction: Direction, confidence: f32, bbox: [f32; 4], panel: u32) -> ArrowItem {
        ArrowItem {
            direction,
            confidence,
            bbox,
            panel,
            on_a_row: false,
        }
    }

    fn from_fit(fit: &arrows::ArrowFit, bbox: [f32; 4], panel: u32) -> ArrowItem {
        let direction = arrows::direction_of(fit.angle_deg, false, false);
        ArrowItem::new(direction, fit.confidence, bbox, panel)
    }
}

fn height(b: &[f32; 4]) -> f32 {
    b[3] - b[1]
}
fn centre_y(b: &[f32; 4]) -> f32 {
    (b[1] + b[3]) / 2.0
}
fn centre_x(b: &[f32; 4]) -> f32 {
    (b[0] + b[2]) / 2.0
}
fn inside(b: &[f32; 4], x: f32, y: f32, pad: f32) -> bool {
    x >= b[0] - pad && x <= b[2] + pad && y >= b[1] - pad && y <= b[3] + pad
}

/// The text of a line without arrow characters and without stray marks at its ends.
fn clean_text(raw: &str) -> (Vec<Direction>, String) {
    let (arrows, text) = split_arrows(raw);
    // On wall signs an arrow pointing down means "back", as the boards here draw it.
    let arrows = arrows
        .into_iter()
        .map(|d| match d {
            Direction::Down => Direction::Back,
            Direction::DownLeft => Direction::BackLeft,
            Direction::DownRight => Direction::BackRight,
            d => d,
        })
        .collect();
    let keep = |c: char| c.is_alphanumeric() || matches!(c, ')' | '(' | '&' | '\'');
    let trimmed = text.trim_matches(|c: char| !keep(c)).to_string();
    (arrows, trimmed)
}

/// A text box split where a run of columns with no ink in it is wider than 0.9 line
/// heights (word spaces are a third of one or less): the pieces are separate lines, as
/// columns of a sign are.
fn split_at_gaps(map: &MarkMap, line: &TextLine) -> Vec<TextLine> {
    let b = line.bounds_px();
    let h = height(&b).max(1.0);
    let (x0, x1) = (b[0].max(0.0) as u32, (b[2].max(0.0) as u32).min(map.width));
    let (y0, y1) = (b[1].max(0.0) as u32, (b[3].max(0.0) as u32).min(map.height));
    let inked: Vec<bool> = (x0..x1)
        .map(|x| {
            (y0..y1).any(|y| {
                let id = map.ids[(y * map.width + x) as usize];
                map.mark(id).is_some_and(|m| !m.panel)
            })
        })
        .collect();
    let mut pieces: Vec<(f32, f32)> = Vec::new();
    let mut gap = 0u32;
    for (i, &on) in inked.iter().enumerate() {
        let x = (x0 + i as u32) as f32;
        if !on {
            gap += 1;
            continue;
        }
        match pieces.last_mut() {
            Some(last) if (gap as f32) < 0.9 * h => last.1 = x + 1.0,
            _ => pieces.push((x, x + 1.0)),
        }
        gap = 0;
    }
    if pieces.len() < 2 {
        return vec![line.clone()];
    }
    let pad = 0.25 * h;
    pieces
        .into_iter()
        .map(|(px0, px1)| {
            let (px0, px1) = ((px0 - pad).max(b[0]), (px1 + pad).min(b[2]));
            TextLine {
                quad_px: [[px0, b[1]], [px1, b[1]], [px1, b[3]], [px0, b[3]]],
                ..line.clone()
            }
        })
        .collect()
}

/// Reads a crop given the OCR's lines (pure: the tests and benchmarks call it directly).
pub fn read_layout(crop: &RgbImage, lines: &[TextLine], known_places: &[String]) -> SignReadout {
    read_layout_with(crop, &MarkMap::of(crop), lines, known_places)
}

fn read_layout_with(
    crop: &RgbImage,
    map: &MarkMap,
    lines: &[TextLine],
    known_places: &[String],
) -> SignReadout {
    let started = std::time::Instant::now();
    let mut texts: Vec<TextItem> = Vec::new();
    let mut char_only_arrows: Vec<([f32; 4], Vec<Direction>)> = Vec::new();
    for line in lines {
        let (char_arrows, text) = clean_text(&line.text);
        let text = range_text::mend(&text).unwrap_or(text);
        // Shapes read as text come out as one or two odd characters ("1日" for a U-turn
        // and a pictogram): a line needs two Latin letters or digits and some confidence.
        let meaningful = text.chars().filter(|c| c.is_ascii_alphanumeric()).count();
        if meaningful < 2 || line.confidence < 0.6 {
            if !char_arrows.is_empty() {
                char_only_arrows.push((line.bounds_px(), char_arrows));
            }
            continue;
        }
        texts.push(TextItem {
            text,
            confidence: line.confidence,
            bbox: line.bounds_px(),
            char_arrows,
        });
    }
    let mut heights: Vec<f32> = texts.iter().map(|t| height(&t.bbox)).collect();
    heights.sort_by(f32::total_cmp);
    let line_h = heights
        .get(heights.len() / 2)
        .copied()
        .unwrap_or(crop.height() as f32 / 5.0)
        .max(6.0);

    let (mut arrow_items, symbols) = figures::find(crop, map, &texts, line_h);
    // Lines inside a pictogram's tile are the pictogram's (a parking "P").
    texts.retain(|t| {
        !symbols
            .iter()
            .any(|s| inside(&s.bbox, centre_x(&t.bbox), centre_y(&t.bbox), 2.0))
    });
    for t in &texts {
        tracing::debug!("text {:?} {:?} {:.2}", t.text, t.bbox, t.confidence);
    }
    // Rule 4: translations. Sizes are compared by the letters' heights: the text
    // boxes carry a margin that hides how much smaller a translation is.
    let letter_h: Vec<f32> = texts.iter().map(|t| letter_height(map, &t.bbox)).collect();
    let mut translations = Vec::new();
    let mut is_translation = vec![false; texts.len()];
    for (i, t) in texts.iter().enumerate() {
        for (j, a) in texts.iter().enumerate() {
            let gap = t.bbox[1] - a.bbox[3];
            let (ah, th) = (height(&a.bbox), height(&t.bbox));
            let smaller = letter_h[i] < 0.8 * letter_h[j];
            if i != j
                && gap > -0.4 * th
                && gap < 0.8 * ah
                && smaller
                && (t.bbox[0] - a.bbox[0]).abs() < 0.9 * ah
            {
                is_translation[i] = true;
                translations.push(t.text.clone());
                break;
            }
        }
    }
    let mut items: Vec<Item> = texts
        .into_iter()
        .zip(is_translation)
        .filter(|(_, tr)| !tr)
        .map(|(t, _)| {
            let bbox = t.bbox;
            let panel = panel_of_box(map, &bbox);
            Item {
                figure: Figure::Text(t),
                bbox,
                panel,
            }
        })
        .collect();
    items.extend(symbols);
    for (bbox, dirs) in char_only_arrows {
        // The recogniser often reads a drawn arrow as an arrow character: the shape is
        // the surer of the two.
        if arrow_items
            .iter()
            .any(|a| crate::perception::trigger::iou(&a.bbox, &bbox) > 0.3)
        {
            continue;
        }
        let panel = panel_of_box(map, &bbox);
        for d in dirs {
            arrow_items.push(ArrowItem::new(d, 0.8, bbox, panel));
        }
    }
    items.sort_by(|a, b| centre_y(&a.bbox).total_cmp(&centre_y(&b.bbox)));
    for it in &items {
        tracing::debug!("item {:?} panel {}", it.bbox, it.panel);
    }
    for a in &arrow_items {
        tracing::debug!("arrow {:?} {:?} panel {}", a.direction, a.bbox, a.panel);
    }

    let mut governed = governing::rules_1_and_2(&items, &mut arrow_items, line_h);
    shared_arrow::shared_arrow(&items, &arrow_items, &mut governed);
    let mut cues = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let mut arrows_of: Vec<&ArrowItem> = governed[i].iter().map(|&k| &arrow_items[k]).collect();
        arrows_of.sort_by(|a, b| a.bbox[0].total_cmp(&b.bbox[0]));
        let (place, label, base_conf, char_arrows) = match &item.figure {
            Figure::Text(t) => (
                snap(&t.text, known_places),
                Label::Text,
                t.confidence,
                t.char_arrows.clone(),
            ),
            Figure::Symbol(p, iou) => (
                snap_symbol(*p, known_places),
                Label::Symbol,
                (*iou).min(1.0),
                Vec::new(),
            ),
        };
        // Arrows seen as shapes first; the recogniser's arrow characters when there are none.
        let mut dirs: Vec<Direction> = if arrows_of.is_empty() {
            char_arrows
        } else {
            Vec::new()
        };
        dirs.dedup();
        for a in &arrows_of {
            if !dirs.contains(&a.direction) {
                dirs.push(a.direction);
            }
        }
        let arrow_conf = arrows_of.iter().map(|a| a.confidence).fold(1.0, f32::min);
        let (dirs, conf) = if dirs.is_empty() {
            (vec![Direction::Locational], base_conf * 0.8)
        } else {
            (dirs, base_conf * arrow_conf)
        };
        if cues
            .iter()
            .any(|c: &ReadCue| c.cue.place == place && c.cue.label == label)
        {
            continue;
        }
        cues.push(ReadCue {
            cue: Cue {
                place,
                label,
                dir: Directions(dirs),
            },
            confidence: conf,
            box_px: item.bbox,
            arrow_boxes_px: arrows_of.iter().map(|a| a.bbox).collect(),
        });
    }
    SignReadout {
        cues,
        translations,
        ocr_ms: 0.0,
        layout_ms: started.elapsed().as_secs_f64() * 1e3,
    }
}

/// The median height of the marks in a text box: its letters' height.
fn letter_height(map: &MarkMap, b: &[f32; 4]) -> f32 {
    let mut hs: Vec<u32> = map
        .marks
        .iter()
        .filter(|m| !m.panel && m.area_px >= 4 && inside(b, m.centroid[0], m.centroid[1], 0.0))
        .map(|m| m.height())
        .collect();
    if hs.is_empty() {
        return height(b);
    }
    hs.sort_unstable();
    hs[hs.len() / 2] as f32
}

/// The panel a box lies on: the panel region most of the pixels just outside it belong
/// to (0 when none does, e.g. a mark at the crop's edge).
fn panel_of_box(map: &MarkMap, b: &[f32; 4]) -> u32 {
    let mut votes: std::collections::BTreeMap<u32, u32> = Default::default();
    let (w, h) = (map.width as i64, map.height as i64);
    let [x0, y0, x1, y1] = b.map(|v| v.round() as i64);
    let pad = 3;
    let mut sample = |x: i64, y: i64| {
        if x >= 0 && y >= 0 && x < w && y < h {
            let id = map.ids[(y * w + x) as usize];
            if map.mark(id).is_some_and(|m| m.panel) {
                *votes.entry(id).or_default() += 1;
            }
        }
    };
    let steps = 8;
    for s in 0..=steps {
        let x = x0 + (x1 - x0) * s / steps;
        let y = y0 + (y1 - y0) * s / steps;
        sample(x, y0 - pad);
        sample(x, y1 + pad);
        sample(x0 - pad, y);
        sample(x1 + pad, y);
    }
    votes
        .into_iter()
        .max_by_key(|(_, n)| *n)
        .map_or(0, |(id, _)| id)
}

fn snap(text: &str, known_places: &[String]) -> String {
    known_places
        .iter()
        .map(|k| (k, crate::cue::place_name_similarity(text, k)))
        .filter(|(_, s)| *s >= SNAP_SIMILARITY)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or_else(|| text.to_string(), |(k, _)| k.clone())
}

/// A pictogram names a known place when exactly one known place shows that pictogram;
/// otherwise its class name.
fn snap_symbol(p: Pictogram, known_places: &[String]) -> String {
    let matching: Vec<&String> = known_places
        .iter()
        .filter(|k| Pictogram::for_place(k) == p && p != Pictogram::Person)
        .collect();
    match matching.as_slice() {
        [one] => (*one).clone(),
        _ => p.class_name().to_string(),
    }
}
