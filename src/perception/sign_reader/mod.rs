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
//! Long because the layout rules are documented beside the code that applies them; marks,
//! arrows and symbols are submodules.

pub(crate) mod arrows;
pub(crate) mod marks;
mod range_text;
mod shaft;
mod shared_arrow;
pub(crate) mod symbols;
mod tiles;

use crate::board_drawing::Pictogram;
use crate::cue::{Cue, Direction, Directions, Label};
use crate::perception::ocr::{split_arrows, OcrEngine, TextLine};
use arrows::Shape;
use image::RgbImage;
use marks::{Mark, MarkMap};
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

/// A figure matching a pictogram this well is that pictogram, even when it is as
/// symmetric as an arrow (stairs, a car).
const STRONG_PICTOGRAM_IOU: f32 = 0.72;
/// A figure matching a pictogram less well than this is no clear pictogram: an arrow
/// read from it is taken instead.
const CLEAR_PICTOGRAM_IOU: f32 = 0.6;
/// A tile's figure is read as an arrow only where it is one piece: its largest piece at
/// least this share of the figure's pixels.
const ONE_PIECE_SHARE: f32 = 0.85;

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

    // Marks that may be arrows or pictograms: not panels, about a line's size, and not
    // letters of a line of text.
    let is_letter = |m: &Mark| {
        texts.iter().any(|t| {
            inside(&t.bbox, m.centroid[0], m.centroid[1], 1.0)
                && (m.height() as f32) < 1.4 * height(&t.bbox)
        })
    };
    let mut arrow_items: Vec<ArrowItem> = Vec::new();
    let mut symbols: Vec<Item> = Vec::new();
    let mut used_holes = std::collections::BTreeSet::new();
    let mut candidates: Vec<&Mark> = map
        .marks
        .iter()
        .filter(|m| m.area_px >= 30 && !m.panel)
        .filter(|m| {
            let size = m.width().max(m.height()) as f32;
            size >= 0.45 * line_h && size <= 6.0 * line_h
        })
        .collect();
    // Largest first, so that a tile or a disc claims the figure cut out of it before the
    // figure is taken for a shape of its own.
    candidates.sort_by_key(|m| std::cmp::Reverse(m.area_px));
    for m in &candidates {
        if used_holes.contains(&m.id) || is_letter(m) {
            continue;
        }
        let mask = map.mask(m);
        let shape = Shape {
            width: m.width(),
            height: m.height(),
            mask: &mask,
        };
        let bbox = m.bbox_f32();
        let panel = panel_of_box(map, &bbox);
        let holes = map.holes(m);
        tracing::debug!(
            "mark {} {:?} light {} area {} panel {panel}, {} holes",
            m.id,
            m.bbox,
            m.light,
            m.area_px,
            holes.len()
        );
        let box_area = (m.width() * m.height()).max(1) as f32;
        let aspect = m.width() as f32 / m.height().max(1) as f32;
        let holes_total: u32 = holes.iter().map(|h| h.area_px).sum();
        // A tile: a filled square (or disc) with something on it. It is never an arrow
        // itself, however its holes make it look; its figure may be.
        let tile_like = !holes.is_empty()
            && (0.7..=1.45).contains(&aspect)
            && (m.area_px + holes_total) as f32 / box_area > 0.75;
        // The tile's figure as its own cuts see it, found once for the three rules below.
        let tile_fit = tile_arrow(crop, m, tile_like);
        // A U-turn (no axis of symmetry, but arrow-like ends) first, on shapes with no
        // holes; then arrows.
        if holes.is_empty() {
            if let Some(score) = arrows::u_turn(&shape) {
                arrow_items.push(ArrowItem::new(Direction::Back, score, bbox, panel));
                continue;
            }
        }
        if !tile_like {
            if let Some(fit) = shape.arrow() {
                arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
                continue;
            }
        }
        let big: Vec<&&Mark> = holes
            .iter()
            .filter(|h| h.area_px as f32 > 0.04 * box_area)
            .collect();
        // A badge: one figure cut out of a disc or square (a pictogram has several
        // pieces, or one with others beside it).
        if big.len() == 1
            && (0.6..=1.6).contains(&aspect)
            && holes_total as f32 <= 1.1 * big[0].area_px as f32
        {
            let hole = big[0];
            let hole_mask = map.mask(hole);
            let hole_shape = Shape {
                width: hole.width(),
                height: hole.height(),
                mask: &hole_mask,
            };
            let fit = shaft::turned_by_shaft(hole_shape.arrow_with(0.8, 1.15), &hole_shape);
            // A one-piece pictogram (stairs, a cross) can be as symmetric as an arrow:
            // a clean arrow wins, then a clear pictogram, then a rough arrow.
            let pictogram =
                classify_tile(map, m, &holes).filter(|(_, iou)| *iou >= CLEAR_PICTOGRAM_IOU);
            let clean = fit.is_some_and(|f| f.symmetry >= 0.88);
            match (fit, pictogram) {
                (_, Some((p, iou))) if !clean || iou >= STRONG_PICTOGRAM_IOU => {
                    used_holes.extend(holes.iter().map(|h| h.id));
                    symbols.push(Item {
                        figure: Figure::Symbol(p, iou),
                        bbox,
                        panel,
                    });
                    continue;
                }
                (Some(fit), _) => {
                    // The hole may be a piece of a blurred figure (an arrow's head
                    // without its shaft): the tile's own cuts see it whole, and the
                    // more symmetric of the two is the arrow.
                    // A way its shaft says beats one from the wider end alone.
                    let fit = match tile_fit {
                        Some(t) if t.symmetry > fit.symmetry || (t.by_shaft && !fit.by_shaft) => t,
                        _ => fit,
                    };
                    used_holes.insert(hole.id);
                    arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
                    continue;
                }
                _ => {}
            }
        }
        let holes_area: u32 = holes.iter().map(|h| h.area_px).sum();
        let fill = (m.area_px + holes_area) as f32 / box_area;
        tracing::debug!(
            "mark {}: {} holes, area {holes_area}, fill {fill:.2}, aspect {aspect:.2}",
            m.id,
            holes.len()
        );
        if !holes.is_empty()
            && (0.7..=1.45).contains(&aspect)
            && fill > 0.6
            && holes_area as f32 > 0.05 * box_area
        {
            // A near-perfect arrow (at the tile's own cuts) wins over a pictogram that
            // is no clear match: an up arrow on a tile is a rough person, while a
            // wheelchair is a rough arrow (symmetry about 0.9).
            let clean_arrow = tile_fit.filter(|f| f.symmetry >= 0.95);
            if let Some((p, iou)) = classify_tile(map, m, &holes)
                .filter(|(_, iou)| clean_arrow.is_none() || *iou >= CLEAR_PICTOGRAM_IOU)
            {
                used_holes.extend(holes.iter().map(|h| h.id));
                symbols.push(Item {
                    figure: Figure::Symbol(p, iou),
                    bbox,
                    panel,
                });
                continue;
            }
        }
        // The figure as the tile's own threshold sees it: a blurred thin arrow that the
        // crop's threshold broke into pieces, or left in none (see `tiles`).
        // Pictograms were looked for above: a figure that is none of them and an arrow
        // at one of the tile's cuts is that arrow.
        if let Some(fit) = tile_fit {
            tracing::debug!("mark {}: tile figure {fit:?}", m.id);
            used_holes.extend(holes.iter().map(|h| h.id));
            arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
            continue;
        }
    }
    // Floor and ceiling bars turn down/up-pointing arrows into floor/ceiling arrows.
    let bars: Vec<&Mark> = candidates
        .iter()
        .copied()
        .chain(
            map.marks
                .iter()
                .filter(|m| m.area_px >= 10 && !m.panel && m.height() <= 6),
        )
        .filter(|m| m.width() >= 3 * m.height().max(1))
        .collect();
    for a in arrow_items.iter_mut() {
        let (w, h) = (a.bbox[2] - a.bbox[0], height(&a.bbox));
        let near = |below: bool| {
            bars.iter().any(|b| {
                let bb = b.bbox_f32();
                let overlap = bb[0] < a.bbox[2] && bb[2] > a.bbox[0];
                let wide = (bb[2] - bb[0]) >= 0.6 * w && (bb[2] - bb[0]) <= 1.8 * w;
                let thin = height(&bb) <= 0.25 * h;
                let placed = if below {
                    bb[1] >= a.bbox[3] - 2.0 && bb[1] <= a.bbox[3] + 0.35 * h
                } else {
                    bb[3] <= a.bbox[1] + 2.0 && bb[3] >= a.bbox[1] - 0.35 * h
                };
                overlap && wide && thin && placed
            })
        };
        a.direction = match a.direction {
            Direction::Back if near(true) => Direction::Down,
            Direction::BackLeft if near(true) => Direction::DownLeft,
            Direction::BackRight if near(true) => Direction::DownRight,
            Direction::Straight if near(false) => Direction::Up,
            d => d,
        };
    }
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

    // Rule 1: arrows on a line's row.
    let mut governed: Vec<Vec<usize>> = vec![Vec::new(); items.len()];
    for (i, item) in items.iter().enumerate() {
        let b = item.bbox;
        let h = height(&b);
        let on_row = |a: &ArrowItem| {
            let size = (a.bbox[2] - a.bbox[0]).max(height(&a.bbox));
            // A big arrow beside a block of lines governs the lines within about its
            // size above and below it (a panel's one arrow).
            let big_reach =
                size >= 1.3 * h && (centre_y(&b) - centre_y(&a.bbox)).abs() <= 0.85 * size;
            a.panel == item.panel
                && ((centre_y(&a.bbox) >= b[1] - 0.25 * h && centre_y(&a.bbox) <= b[3] + 0.25 * h)
                    || (centre_y(&b) >= a.bbox[1] && centre_y(&b) <= a.bbox[3])
                    || big_reach)
        };
        let between_clear = |a: &ArrowItem| {
            let (lo, hi) = if a.bbox[2] <= b[0] + 0.3 * h {
                (a.bbox[2], b[0])
            } else {
                (b[2], a.bbox[0])
            };
            !items.iter().enumerate().any(|(j, o)| {
                j != i
                    && o.panel == item.panel
                    && centre_x(&o.bbox) > lo
                    && centre_x(&o.bbox) < hi
                    && centre_y(&o.bbox) > b[1] - 0.5 * h
                    && centre_y(&o.bbox) < b[3] + 0.5 * h
            })
        };
        let left: Vec<usize> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| on_row(a) && a.bbox[2] <= b[0] + 0.3 * h && between_clear(a))
            .map(|(k, _)| k)
            .collect();
        let right: Vec<usize> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| on_row(a) && a.bbox[0] >= b[2] - 0.3 * h && between_clear(a))
            .map(|(k, _)| k)
            .collect();
        let gap_left = left
            .iter()
            .map(|&k| b[0] - arrow_items[k].bbox[2])
            .fold(f32::INFINITY, f32::min);
        let gap_right = right
            .iter()
            .map(|&k| arrow_items[k].bbox[0] - b[2])
            .fold(f32::INFINITY, f32::min);
        governed[i] = if gap_left <= gap_right { left } else { right };
    }
    for g in &governed {
        for &k in g {
            arrow_items[k].on_a_row = true;
        }
    }
    // Rule 2: heading arrows.
    for (i, item) in items.iter().enumerate() {
        if !governed[i].is_empty() {
            continue;
        }
        if let Figure::Text(t) = &item.figure {
            if !t.char_arrows.is_empty() {
                continue;
            }
        }
        let b = item.bbox;
        let h = height(&b);
        let above: Vec<(usize, f32)> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| {
                !a.on_a_row
                    && a.panel == item.panel
                    && a.bbox[3] <= b[1] + 0.3 * h
                    && a.bbox[2] >= b[0] - 1.5 * h.min(line_h)
                    && a.bbox[0] <= b[2]
            })
            .map(|(k, a)| (k, b[1] - a.bbox[3]))
            .collect();
        if let Some(&(nearest, _)) = above.iter().min_by(|x, y| x.1.total_cmp(&y.1)) {
            let row_y = centre_y(&arrow_items[nearest].bbox);
            let row_h = height(&arrow_items[nearest].bbox);
            governed[i] = above
                .iter()
                .filter(|(k, _)| (centre_y(&arrow_items[*k].bbox) - row_y).abs() < 0.5 * row_h)
                .map(|(k, _)| *k)
                .collect();
        }
    }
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

/// The arrow a tile's figure is, as the tile's own cuts see it (`tiles`), if the mark is
/// a tile and the figure at one of the cuts one piece and a clean arrow: the first such
/// cut, Otsu's before the deeper ones (a cut nearer the ink can leave a shaft without its
/// head).
fn tile_arrow(crop: &RgbImage, tile: &Mark, tile_like: bool) -> Option<arrows::ArrowFit> {
    if !tile_like {
        return None;
    }
    tiles::figures_on(crop, tile)
        .iter()
        .filter(|figure| figure.whole_share >= ONE_PIECE_SHARE)
        .find_map(|figure| {
            let shape = Shape {
                width: figure.width,
                height: figure.height,
                mask: &figure.mask,
            };
            let fit = shaft::figure_arrow(&shape, 0.85);
            tracing::trace!(
                "tile {:?}: figure {}x{}, {fit:?}\n{}",
                tile.bbox,
                figure.width,
                figure.height,
                shape.picture()
            );
            fit
        })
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

/// The pictogram a tile shows: its holes as the figure, over the tile's box.
fn classify_tile(map: &MarkMap, tile: &Mark, holes: &[&Mark]) -> Option<(Pictogram, f32)> {
    let [x0, y0, x1, y1] = tile.bbox;
    let hole_ids: std::collections::BTreeSet<u32> = holes.iter().map(|h| h.id).collect();
    let mut figure = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        for x in x0..x1 {
            figure.push(hole_ids.contains(&map.ids[(y * map.width + x) as usize]));
        }
    }
    symbols::classify(&Shape {
        width: x1 - x0,
        height: y1 - y0,
        mask: &figure,
    })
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
