//! A sign board drawn in a [`BoardStyle`]: its cues grouped by direction, laid out in the
//! style's layout, with its arrows ([`super::arrow_glyphs`]), typeface, colours and
//! translations ([`super::styles`]).

use super::arrow_glyphs::draw_arrow;
use super::styles::{translation, ArrowStyle, BoardLayout, BoardStyle};
use super::{draw_pictogram, Pictogram};
use crate::cue::{Cue, Direction, Label};
use crate::floorplan::SignFeature;
use ab_glyph::PxScale;
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_filled_rect_mut, draw_text_mut, text_size};
use imageproc::rect::Rect;

/// One printed line of a group: a text cue or a symbol cue.
struct Line<'a> {
    cue: &'a Cue,
}

/// Cues with the same directions, in the order they first appear.
struct Group<'a> {
    directions: Vec<Direction>,
    lines: Vec<Line<'a>>,
}

fn is_locational(cue: &Cue) -> bool {
    cue.dir.0.is_empty() || cue.dir.iter().all(|d| d == Direction::Locational)
}

fn groups_of(sign: &SignFeature) -> (Vec<&Cue>, Vec<Group<'_>>) {
    let mut header = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    for cue in &sign.cues {
        if is_locational(cue) {
            header.push(cue);
            continue;
        }
        let dirs: Vec<Direction> = cue
            .dir
            .iter()
            .filter(|d| *d != Direction::Locational)
            .collect();
        match groups.iter_mut().find(|g| g.directions == dirs) {
            Some(g) => g.lines.push(Line { cue }),
            None => groups.push(Group {
                directions: dirs,
                lines: vec![Line { cue }],
            }),
        }
    }
    (header, groups)
}

/// Height of a text line and of its translation, in row units.
const TRANSLATION_ROWS: f32 = 0.6;
const HEADER_ROWS: f32 = 1.35;
const DIVIDER_ROWS: f32 = 0.3;

/// Renders `sign` `width_px` wide in `style`.
pub fn render_board_styled(sign: &SignFeature, width_px: u32, style: &BoardStyle) -> RgbImage {
    let width_px = width_px.clamp(64, 4096);
    let (header, groups) = groups_of(sign);
    let layout = match style.layout {
        BoardLayout::ArrowColumns if !(2..=3).contains(&groups.len()) => {
            BoardLayout::ArrowHeadsGroup
        }
        other => other,
    };
    let line_rows = |g: &Group| -> f32 {
        g.lines
            .iter()
            .map(|l| 1.0 + translation_rows(style, l.cue))
            .sum::<f32>()
    };
    let header_rows: f32 = header
        .iter()
        .map(|c| HEADER_ROWS + translation_rows(style, c))
        .sum();
    let body_rows: f32 = match layout {
        BoardLayout::ArrowBeforeText | BoardLayout::ArrowAfterText => {
            groups.iter().map(line_rows).sum()
        }
        BoardLayout::ArrowHeadsGroup => groups.iter().map(|g| 1.0 + line_rows(g)).sum(),
        BoardLayout::ArrowColumns => groups
            .iter()
            .map(|g| 1.0 + line_rows(g))
            .fold(0.0, f32::max),
        BoardLayout::SplitPanels => {
            groups.iter().map(|g| line_rows(g).max(1.6)).sum::<f32>()
                + DIVIDER_ROWS * groups.len().saturating_sub(1) as f32
        }
    };
    let rows = (header_rows + body_rows).max(1.0);
    let [w_m, h_m] = sign.size_m;
    let aspect = if w_m > 0.0 && h_m > 0.0 {
        h_m / w_m
    } else {
        0.5
    };
    let min_row_px = (width_px / 10).max(24) as f32;
    let height_px = ((width_px as f64 * aspect).round() as f32)
        .max(rows * min_row_px)
        .min(4096.0) as u32;
    let scheme = style.scheme;
    let mut image = RgbImage::from_pixel(width_px, height_px, scheme.panel);
    let margin = (min_row_px / 5.0).max(3.0);
    let row_px = (height_px as f32 - 2.0 * margin) / rows;
    let mut pen = Pen {
        image: &mut image,
        style,
        row_px,
        margin,
    };
    let mut y = margin;
    // "You are here": an inverted header panel across the top.
    if !header.is_empty() {
        let panel_h = header_rows * row_px;
        let rect = Rect::at(0, 0).of_size(width_px, (y + panel_h).round().max(1.0) as u32);
        draw_filled_rect_mut(pen.image, rect, scheme.ink);
        for cue in &header {
            let h = HEADER_ROWS * row_px;
            pen.cue_line(
                cue,
                margin * 2.0,
                y,
                h,
                width_px as f32 - margin * 4.0,
                [scheme.panel, scheme.ink],
            );
            y += h + translation_rows(style, cue) * row_px;
        }
        y += margin;
    }
    let full_width = width_px as f32 - 2.0 * margin;
    let glyph = row_px * 0.72;
    match layout {
        BoardLayout::ArrowBeforeText | BoardLayout::ArrowAfterText => {
            for g in &groups {
                for line in &g.lines {
                    let arrows_w = arrows_width(g.directions.len(), glyph);
                    let cy = y + row_px / 2.0;
                    if layout == BoardLayout::ArrowBeforeText {
                        pen.arrows(&g.directions, margin * 2.0, cy, glyph);
                        let x = margin * 2.0 + arrows_w + glyph / 2.0;
                        pen.line_with_translation(line.cue, x, y, full_width - x);
                    } else {
                        let text_w = full_width - arrows_w - glyph;
                        pen.line_with_translation(line.cue, margin * 2.0, y, text_w);
                        pen.arrows(
                            &g.directions,
                            width_px as f32 - margin * 2.0 - arrows_w,
                            cy,
                            glyph,
                        );
                    }
                    y += row_px * (1.0 + translation_rows(style, line.cue));
                }
            }
        }
        BoardLayout::ArrowHeadsGroup => {
            for g in &groups {
                pen.arrows(&g.directions, margin * 2.0, y + row_px / 2.0, glyph);
                y += row_px;
                for line in &g.lines {
                    let x = margin * 2.0 + glyph * 0.4;
                    pen.line_with_translation(line.cue, x, y, full_width - x);
                    y += row_px * (1.0 + translation_rows(style, line.cue));
                }
            }
        }
        BoardLayout::ArrowColumns => {
            let column_w = full_width / groups.len() as f32;
            for (i, g) in groups.iter().enumerate() {
                let left = margin + i as f32 * column_w + margin;
                let mut cy = y;
                pen.arrows(&g.directions, left, cy + row_px / 2.0, glyph);
                cy += row_px;
                for line in &g.lines {
                    // A gap between columns wider than a word space, as column signs leave.
                    pen.line_with_translation(
                        line.cue,
                        left,
                        cy,
                        column_w - 2.0 * margin - row_px * 0.6,
                    );
                    cy += row_px * (1.0 + translation_rows(style, line.cue));
                }
            }
        }
        BoardLayout::SplitPanels => {
            for (i, g) in groups.iter().enumerate() {
                if i > 0 {
                    let t = (row_px * 0.08).max(2.0);
                    let mid = y + DIVIDER_ROWS * row_px / 2.0 - t / 2.0;
                    let rect = Rect::at(0, mid.round() as i32).of_size(width_px, t.round() as u32);
                    draw_filled_rect_mut(pen.image, rect, scheme.ink);
                    y += DIVIDER_ROWS * row_px;
                }
                let panel_h = line_rows(g).max(1.6) * row_px;
                let big = (panel_h * 0.8).min(row_px * 1.5);
                let arrows_w = arrows_width(g.directions.len(), big);
                pen.arrows(&g.directions, margin * 2.0, y + panel_h / 2.0, big);
                let x = margin * 2.0 + arrows_w + glyph / 2.0;
                let mut ly = y + (panel_h - line_rows(g) * row_px) / 2.0;
                for line in &g.lines {
                    pen.line_with_translation(line.cue, x, ly, full_width - x);
                    ly += row_px * (1.0 + translation_rows(style, line.cue));
                }
                y += panel_h;
            }
        }
    }
    if sign.occlusion > 0.0 {
        let hidden = (height_px as f64 * sign.occlusion.clamp(0.0, 0.9)).round() as u32;
        if hidden > 0 {
            let occluder = Rect::at(0, (height_px - hidden) as i32).of_size(width_px, hidden);
            draw_filled_rect_mut(&mut image, occluder, super::OCCLUDER_RGB);
        }
    }
    image
}

fn translation_rows(style: &BoardStyle, cue: &Cue) -> f32 {
    if style.bilingual && cue.label == Label::Text && translation(&cue.place).is_some() {
        TRANSLATION_ROWS
    } else {
        0.0
    }
}

fn arrows_width(n: usize, glyph: f32) -> f32 {
    n as f32 * glyph + n.saturating_sub(1) as f32 * glyph / 4.0
}

/// Draws onto one board in one style.
struct Pen<'a> {
    image: &'a mut RgbImage,
    style: &'a BoardStyle,
    row_px: f32,
    margin: f32,
}

impl Pen<'_> {
    /// A cue's line at (x, top), `available` px wide, and its translation below it.
    fn line_with_translation(&mut self, cue: &Cue, x: f32, top: f32, available: f32) {
        let colours = [self.style.scheme.ink, self.style.scheme.panel];
        self.cue_line(cue, x, top, self.row_px, available, colours);
    }

    fn cue_line(
        &mut self,
        cue: &Cue,
        x: f32,
        top: f32,
        height: f32,
        available: f32,
        [ink, panel]: [Rgb<u8>; 2],
    ) {
        match cue.label {
            Label::Text => {
                let (bottom, size) = self.text(&cue.place, x, top, height, available, ink);
                if self.style.bilingual {
                    if let Some(t) = translation(&cue.place) {
                        // Right under the name, smaller, as bilingual boards print it.
                        let small = (size * 0.62).min(self.row_px * TRANSLATION_ROWS * 0.62);
                        self.text_sized(&t, x, bottom + 0.12 * size, small, available, ink);
                    }
                }
            }
            Label::Symbol => {
                let size = (height * 0.8).round() as i32;
                draw_pictogram(
                    self.image,
                    Pictogram::for_place(&cue.place),
                    x.round() as i32,
                    (top + height / 2.0).round() as i32,
                    size,
                    [ink, panel],
                    matches!(self.style.arrow, ArrowStyle::InDisc),
                );
            }
        }
        let _ = self.margin;
    }

    /// Text centred in a band `height` tall at `top`, shrunk to fit `available`: the
    /// bottom of its line box and its size.
    fn text(
        &mut self,
        text: &str,
        x: f32,
        top: f32,
        height: f32,
        available: f32,
        ink: Rgb<u8>,
    ) -> (f32, f32) {
        let size = self.fitted_size(text, height * 0.62, available);
        let y = top + (height - size) / 2.0;
        self.text_sized(text, x, y, size, available, ink);
        (y + size, size)
    }

    fn fitted_size(&self, text: &str, size: f32, available: f32) -> f32 {
        let face = self.style.font.face();
        let widen = self.style.font.width_factor();
        let (w, _) = text_size(
            PxScale {
                x: size * widen,
                y: size,
            },
            face,
            text,
        );
        if available > 8.0 && w as f32 > available {
            size * available / w as f32
        } else {
            size
        }
    }

    /// Text of font size `size` (shrunk to fit `available`) with its line box at `top`.
    fn text_sized(
        &mut self,
        text: &str,
        x: f32,
        top: f32,
        size: f32,
        available: f32,
        ink: Rgb<u8>,
    ) {
        let size = self.fitted_size(text, size, available);
        let face = self.style.font.face();
        let scale = PxScale {
            x: size * self.style.font.width_factor(),
            y: size,
        };
        draw_text_mut(
            self.image,
            ink,
            x.round() as i32,
            top.round() as i32,
            scale,
            face,
            text,
        );
    }

    /// Arrows for `directions`, the first centred `glyph / 2` right of `left`.
    fn arrows(&mut self, directions: &[Direction], left: f32, cy: f32, glyph: f32) {
        let mut x = left + glyph / 2.0;
        for &d in directions {
            draw_arrow(self.image, d, x, cy, glyph, self.style);
            x += glyph + glyph / 4.0;
        }
    }
}
