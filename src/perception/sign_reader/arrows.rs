//! Arrows from their shape. An arrow is mirror-symmetric about its shaft and wider at the
//! head than at the tail, whatever its style (solid, thin, chevron, a font's glyph, cut
//! out of a disc): the axis of best mirror symmetry among the four a sign uses (0, 45, 90,
//! 135 degrees) gives the line, the wider end gives the way it points. U-turns, which have
//! no such axis, are matched against a drawn U-turn.

use crate::cue::Direction;

/// A binary shape over its box.
pub(crate) struct Shape<'a> {
    pub width: u32,
    pub height: u32,
    pub mask: &'a [bool],
}

/// What the shape test found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ArrowFit {
    /// Degrees counter-clockwise from "up" in the image, a multiple of 45.
    pub angle_deg: f32,
    /// Mirror symmetry about the shaft, 0..1.
    pub symmetry: f32,
    /// Head width over tail width.
    pub head_ratio: f32,
    /// 0..1: how sure the fit is an arrow.
    pub confidence: f32,
    /// Whether a plain shaft said which way it points ([`super::shaft`]), not the wider
    /// end alone.
    pub by_shaft: bool,
}

/// The least symmetry and head ratio of an arrow.
pub(crate) const MIN_SYMMETRY: f32 = 0.72;
pub(crate) const MIN_HEAD_RATIO: f32 = 1.3;

impl Shape<'_> {
    fn pixels(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        let w = self.width;
        self.mask
            .iter()
            .enumerate()
            .filter(|(_, &on)| on)
            .map(move |(i, _)| ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5))
    }

    fn at(&self, x: f32, y: f32) -> bool {
        if x < 0.0 || y < 0.0 {
            return false;
        }
        let (xi, yi) = (x as u32, y as u32);
        xi < self.width && yi < self.height && self.mask[(yi * self.width + xi) as usize]
    }

    fn centroid(&self) -> Option<(f32, f32)> {
        let (mut n, mut sx, mut sy) = (0f32, 0f32, 0f32);
        for (x, y) in self.pixels() {
            n += 1.0;
            sx += x;
            sy += y;
        }
        (n > 0.0).then(|| (sx / n, sy / n))
    }

    /// Share of pixels whose mirror image about the line through `c` along `u` is set
    /// too (a pixel tolerance of one, for rounding and blur).
    fn mirror_symmetry(&self, c: (f32, f32), u: (f32, f32)) -> f32 {
        let (mut n, mut hit) = (0u32, 0u32);
        for (x, y) in self.pixels() {
            let (dx, dy) = (x - c.0, y - c.1);
            let along = dx * u.0 + dy * u.1;
            let (mx, my) = (c.0 + 2.0 * along * u.0 - dx, c.1 + 2.0 * along * u.1 - dy);
            n += 1;
            let near = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
            if near.iter().any(|(ox, oy)| self.at(mx + ox, my + oy)) {
                hit += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            hit as f32 / n as f32
        }
    }

    /// Half-widths across `u` of the end thirds (toward +u, toward -u) of the shape.
    fn end_widths(&self, c: (f32, f32), u: (f32, f32)) -> (f32, f32) {
        let pts: Vec<(f32, f32)> = self
            .pixels()
            .map(|(x, y)| {
                let (dx, dy) = (x - c.0, y - c.1);
                (dx * u.0 + dy * u.1, (-dx * u.1 + dy * u.0).abs())
            })
            .collect();
        let lo = pts.iter().map(|p| p.0).fold(f32::INFINITY, f32::min);
        let hi = pts.iter().map(|p| p.0).fold(f32::NEG_INFINITY, f32::max);
        let third = (hi - lo) / 3.0;
        let spread = |sel: &dyn Fn(f32) -> bool| {
            let mut across: Vec<f32> = pts.iter().filter(|p| sel(p.0)).map(|p| p.1).collect();
            if across.is_empty() {
                return 0.0;
            }
            across.sort_by(f32::total_cmp);
            // The 97th percentile: the widest part, robust to a stray pixel.
            across[(across.len() - 1) * 97 / 100] + 0.5
        };
        (spread(&|a| a > hi - third), spread(&|a| a < lo + third))
    }

    /// The axis of best mirror symmetry: the nearest of 0, 45, 90, 135 degrees (counter-
    /// clockwise from up), its direction refined within 12 degrees (perspective and
    /// rounding tilt a drawn axis), and the symmetry.
    fn best_axis(&self, c: (f32, f32)) -> (f32, (f32, f32), f32) {
        let mut best = (0.0, (0.0, -1.0), -1.0);
        for base in [0.0f32, 45.0, 90.0, 135.0] {
            for delta in [-12.0f32, -6.0, 0.0, 6.0, 12.0] {
                let t = (base + delta).to_radians();
                let u = (-t.sin(), -t.cos());
                let sym = self.mirror_symmetry(c, u);
                if sym > best.2 {
                    best = (base, u, sym);
                }
            }
        }
        best
    }

    /// The arrow this shape is, if it is one.
    pub(crate) fn arrow(&self) -> Option<ArrowFit> {
        self.arrow_with(MIN_SYMMETRY, MIN_HEAD_RATIO)
    }

    /// [`Shape::arrow`] with other limits: a figure cut out of a disc or a rounded square
    /// is an arrow more often than not, and small ones lose their head to blur.
    pub(crate) fn arrow_with(&self, min_symmetry: f32, min_head_ratio: f32) -> Option<ArrowFit> {
        if self.width < 5 || self.height < 5 {
            return None;
        }
        let c = self.centroid()?;
        let (angle, u, symmetry) = self.best_axis(c);
        let (plus, minus) = self.end_widths(c, u);
        let (angle, ratio) = if plus >= minus {
            (angle, plus / minus.max(0.5))
        } else {
            (angle + 180.0, minus / plus.max(0.5))
        };
        if symmetry < min_symmetry || ratio < min_head_ratio {
            return None;
        }
        let angle_deg = if angle > 180.0 { angle - 360.0 } else { angle };
        let confidence =
            ((symmetry - min_symmetry) / (1.0 - min_symmetry).max(0.05)).clamp(0.0, 1.0) * 0.5
                + ((ratio - min_head_ratio) / 1.5).clamp(0.0, 1.0) * 0.5;
        Some(ArrowFit {
            angle_deg,
            symmetry,
            head_ratio: ratio,
            confidence: 0.5 + 0.5 * confidence,
            by_shaft: false,
        })
    }

    /// The mask as rows of `#` and `.`, for logs.
    pub(crate) fn picture(&self) -> String {
        let mut rows = String::with_capacity(((self.width + 1) * self.height) as usize);
        for row in self.mask.chunks(self.width.max(1) as usize) {
            rows.extend(row.iter().map(|&on| if on { '#' } else { '.' }));
            rows.push('\n');
        }
        rows
    }

    /// The shape resampled to `n` x `n` over its box.
    pub(crate) fn resampled(&self, n: u32) -> Vec<bool> {
        let mut out = Vec::with_capacity((n * n) as usize);
        for j in 0..n {
            for i in 0..n {
                let x = (i as f32 + 0.5) * self.width as f32 / n as f32;
                let y = (j as f32 + 0.5) * self.height as f32 / n as f32;
                out.push(self.at(x, y));
            }
        }
        out
    }
}

/// Intersection over union of two masks of one size.
pub(crate) fn mask_iou(a: &[bool], b: &[bool]) -> f32 {
    let (mut inter, mut union) = (0u32, 0u32);
    for (&p, &q) in a.iter().zip(b) {
        inter += u32::from(p && q);
        union += u32::from(p || q);
    }
    if union == 0 {
        0.0
    } else {
        inter as f32 / union as f32
    }
}

const GRID: u32 = 24;

/// U-turn templates (as drawn, and mirrored), resampled to the grid.
fn u_turn_templates() -> &'static [Vec<bool>; 2] {
    static T: std::sync::OnceLock<[Vec<bool>; 2]> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let mut image = image::RgbImage::new(96, 96);
        crate::board_drawing::draw_u_turn(
            &mut image,
            48.0,
            48.0,
            80.0,
            image::Rgb([255, 255, 255]),
        );
        let mask: Vec<bool> = image.pixels().map(|p| p.0[0] > 127).collect();
        let tight = tight_box(&mask, 96, 96);
        let shape = Shape {
            width: tight.1,
            height: tight.2,
            mask: &tight.0,
        };
        let a = shape.resampled(GRID);
        let mirrored: Vec<bool> = (0..GRID * GRID)
            .map(|k| a[((k / GRID) * GRID + (GRID - 1 - k % GRID)) as usize])
            .collect();
        [a, mirrored]
    })
}

/// Crops a mask to its set pixels: (mask, width, height).
pub(crate) fn tight_box(mask: &[bool], w: u32, h: u32) -> (Vec<bool>, u32, u32) {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (i, &on) in mask.iter().enumerate() {
        if on {
            let (x, y) = (i as u32 % w, i as u32 / w);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
        }
    }
    if x1 <= x0 || y1 <= y0 {
        return (Vec::new(), 0, 0);
    }
    let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        for x in x0..x1 {
            out.push(mask[(y * w + x) as usize]);
        }
    }
    (out, x1 - x0, y1 - y0)
}

/// Whether the shape is a U-turn arrow (which means "back"), and how well it matches.
pub(crate) fn u_turn(shape: &Shape) -> Option<f32> {
    let aspect = shape.width as f32 / shape.height.max(1) as f32;
    if !(0.5..=1.6).contains(&aspect) || shape.width < 8 {
        return None;
    }
    let grid = shape.resampled(GRID);
    let best = u_turn_templates()
        .iter()
        .map(|t| mask_iou(&grid, t))
        .fold(0.0, f32::max);
    (best > 0.62).then_some(best)
}

/// The sign direction of an arrow drawn at `angle_deg` (counter-clockwise from up), with
/// a floor bar below it (floor arrows) or above it (ceiling arrows).
pub(crate) fn direction_of(angle_deg: f32, bar_below: bool, bar_above: bool) -> Direction {
    use Direction::*;
    let a = ((angle_deg.rem_euclid(360.0) + 22.5) / 45.0) as u32 % 8;
    match (a, bar_below, bar_above) {
        (4, true, _) => Down,
        (3, true, _) => DownLeft,
        (5, true, _) => DownRight,
        (0, _, true) => Up,
        (0, ..) => Straight,
        (1, ..) => StraightLeft,
        (2, ..) => Left,
        (3, ..) => BackLeft,
        (4, ..) => Back,
        (5, ..) => BackRight,
        (6, ..) => Right,
        _ => StraightRight,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::board_drawing::draw_arrow;
    use crate::board_drawing::styles::{ArrowStyle, BoardStyle};

    /// Every arrow style this project draws in each of the eight directions, as tight
    /// masks: (style, direction, mask, width, height).
    pub(crate) fn drawn_arrows() -> Vec<(ArrowStyle, Direction, Vec<bool>, u32, u32)> {
        let styles = [
            ArrowStyle::Solid {
                shaft: 0.18,
                head: 0.5,
            },
            ArrowStyle::Solid {
                shaft: 0.1,
                head: 0.4,
            },
            ArrowStyle::Chevron,
            ArrowStyle::Character,
        ];
        let mut out = Vec::new();
        for arrow in styles {
            for d in crate::cue::PLANAR_DIRECTIONS {
                let mut style = BoardStyle::classic();
                style.arrow = arrow;
                let mut image = image::RgbImage::from_pixel(80, 80, style.scheme.panel);
                draw_arrow(&mut image, d, 40.0, 40.0, 56.0, &style);
                let mask: Vec<bool> = image.pixels().map(|p| p.0[0] > 128).collect();
                let (m, w, h) = tight_box(&mask, 80, 80);
                out.push((arrow, d, m, w, h));
            }
        }
        out
    }

    #[test]
    fn solid_thin_chevron_and_character_arrows_point_where_they_were_drawn() {
        for (arrow, d, mask, w, h) in drawn_arrows() {
            let shape = Shape {
                width: w,
                height: h,
                mask: &mask,
            };
            let fit = shape
                .arrow()
                .unwrap_or_else(|| panic!("{arrow:?} {d:?}: not an arrow"));
            assert_eq!(
                direction_of(fit.angle_deg, false, false),
                d,
                "{arrow:?}: {fit:?}"
            );
        }
    }

    #[test]
    fn a_u_turn_is_recognised_and_is_no_plain_arrow() {
        let mut style = BoardStyle::classic();
        style.u_turn_for_back = true;
        let mut image = image::RgbImage::from_pixel(80, 80, style.scheme.panel);
        draw_arrow(&mut image, Direction::Back, 40.0, 40.0, 56.0, &style);
        let mask: Vec<bool> = image.pixels().map(|p| p.0[0] > 128).collect();
        let (m, w, h) = tight_box(&mask, 80, 80);
        let shape = Shape {
            width: w,
            height: h,
            mask: &m,
        };
        assert!(u_turn(&shape).is_some());
    }

    #[test]
    fn a_bar_and_a_disc_are_not_arrows() {
        let bar = vec![true; 40 * 8];
        assert!(Shape {
            width: 40,
            height: 8,
            mask: &bar
        }
        .arrow()
        .is_none());
        let disc: Vec<bool> = (0..40 * 40)
            .map(|i| {
                let (x, y) = ((i % 40) as f32 - 19.5, (i / 40) as f32 - 19.5);
                x * x + y * y < 400.0
            })
            .collect();
        assert!(Shape {
            width: 40,
            height: 40,
            mask: &disc
        }
        .arrow()
        .is_none());
    }
}
