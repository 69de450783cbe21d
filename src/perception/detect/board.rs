//! The built-in detector: each OCR text line (arrow glyphs included) seeds a flood fill of
//! the colour around it; the filled region's bounds are the board, and lines whose boards
//! overlap are one board ([`BoardGrouping`]'s panel rules).

use super::{DetectError, Detection, SignDetector};
use crate::perception::ocr::{OcrEngine, TextLine};
use crate::perception::trigger::iou;
use image::RgbImage;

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
            let arrows_only = !line.text.is_empty()
                && crate::perception::ocr::split_arrows(&line.text)
                    .1
                    .is_empty();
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
