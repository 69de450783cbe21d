//! The figure printed on a tile (a light square with a dark arrow, a dark disc with a
//! light one), found by the tile's own threshold rather than the crop's.
//!
//! Why: the crop's one Otsu threshold is set by the board and its text. On a real
//! camera's crop a thin arrow stroke on a small tile is blurred to a grey between the
//! two, and at that threshold it falls apart into pieces (a head and a shaft), or melts
//! into the tile's dark frame; the pieces are no arrow and the tile, a square with
//! holes, was then taken for one. Inside the tile only the tile's colour and the
//! figure's are present, so a threshold over the tile's interior cuts them apart again.

use image::{GrayImage, Luma, RgbImage};
use imageproc::region_labelling::{connected_components, Connectivity};

use super::marks::Mark;

/// A figure over its own box (row-major mask).
pub(crate) struct TileFigure {
    pub width: u32,
    pub height: u32,
    pub mask: Vec<bool>,
    /// The piece's share of all the figure-side pixels at its cut: an arrow is one
    /// piece, a pictogram (a lift's two triangles, a person's head) several.
    pub whole_share: f32,
}

/// The interior left after this share of the tile's side is taken off each edge: the
/// tile's blurred rim is neither tile nor figure.
const RIM_SHARE: f32 = 0.1;

/// Where between the tile's colour and the figure's darkest (or lightest) ink the
/// interior is cut, as shares of the way from the ink to the interior's Otsu level: a
/// blurred thin stroke keeps its shape at a cut nearer its core, where the halo that
/// blur spreads round it is left out.
const CUTS: [f32; 3] = [1.0, 0.6, 0.3];

/// The figures on `tile` (a mark of the crop), one per cut of [`CUTS`]: at each, the
/// largest piece of the interior on the figure's side of the cut, where it covers a
/// useful share of the interior (3 % to 70 %).
pub(crate) fn figures_on(crop: &RgbImage, tile: &Mark) -> Vec<TileFigure> {
    let [x0, y0, x1, y1] = tile.bbox;
    let (w, h) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
    let rim_x = ((w as f32 * RIM_SHARE).round() as u32).max(1);
    let rim_y = ((h as f32 * RIM_SHARE).round() as u32).max(1);
    if w < 8 + 2 * rim_x || h < 8 + 2 * rim_y || x1 > crop.width() || y1 > crop.height() {
        return Vec::new();
    }
    let (ix0, iy0) = (x0 + rim_x, y0 + rim_y);
    let (iw, ih) = (w - 2 * rim_x, h - 2 * rim_y);
    let inner = GrayImage::from_fn(iw, ih, |x, y| {
        let p = crop.get_pixel(ix0 + x, iy0 + y).0;
        Luma([((p[0] as u32 * 299 + p[1] as u32 * 587 + p[2] as u32 * 114) / 1000) as u8])
    });
    let (lo, hi) = inner
        .pixels()
        .fold((255u8, 0u8), |(lo, hi), p| (lo.min(p.0[0]), hi.max(p.0[0])));
    // A plain tile (no figure, or one too faint to tell) has no second colour.
    if hi.saturating_sub(lo) < 24 {
        return Vec::new();
    }
    let level = imageproc::contrast::otsu_level(&inner) as f32;
    let ink = if tile.light { lo as f32 } else { hi as f32 };
    CUTS.iter()
        .filter_map(|&share| {
            let cut = ink + share * (level - ink);
            let figure_px = GrayImage::from_fn(iw, ih, |x, y| {
                let v = inner.get_pixel(x, y).0[0] as f32;
                let on = if tile.light { v <= cut } else { v > cut };
                Luma([if on { 255 } else { 0 }])
            });
            largest_piece(&figure_px)
        })
        .collect()
}

/// The largest 8-connected piece of a binary image, over its own box, if it covers
/// 3 % to 70 % of the image.
fn largest_piece(binary: &GrayImage) -> Option<TileFigure> {
    let (iw, ih) = binary.dimensions();
    let labels = connected_components(binary, Connectivity::Eight, Luma([0u8]));
    let n = labels.pixels().map(|p| p.0[0]).max().unwrap_or(0) as usize;
    if n == 0 {
        return None;
    }
    let mut area = vec![0u32; n];
    for p in labels.pixels() {
        if p.0[0] > 0 {
            area[p.0[0] as usize - 1] += 1;
        }
    }
    let total: u32 = area.iter().sum();
    let (best, best_area) = area
        .iter()
        .enumerate()
        .max_by_key(|(_, a)| **a)
        .map(|(i, a)| (i as u32 + 1, *a))?;
    let share = best_area as f32 / (iw * ih) as f32;
    if !(0.03..=0.7).contains(&share) {
        return None;
    }
    let (mut bx0, mut by0, mut bx1, mut by1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in labels.enumerate_pixels() {
        if p.0[0] == best {
            bx0 = bx0.min(x);
            by0 = by0.min(y);
            bx1 = bx1.max(x + 1);
            by1 = by1.max(y + 1);
        }
    }
    let (fw, fh) = (bx1 - bx0, by1 - by0);
    let mut mask = Vec::with_capacity((fw * fh) as usize);
    for y in by0..by1 {
        for x in bx0..bx1 {
            mask.push(labels.get_pixel(x, y).0[0] == best);
        }
    }
    Some(TileFigure {
        width: fw,
        height: fh,
        mask,
        whole_share: best_area as f32 / total.max(1) as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A light tile with a thin dark left arrow, blurred so that the crop-wide
    /// threshold would cut its stroke: the tile's own threshold finds one figure, an
    /// arrow pointing left.
    #[test]
    fn a_blurred_thin_arrow_on_a_light_tile_is_one_left_arrow() {
        let mut crop = RgbImage::from_pixel(60, 60, Rgb([20, 20, 20]));
        for y in 10..50 {
            for x in 10..50 {
                crop.put_pixel(x, y, Rgb([200, 200, 190]));
            }
        }
        let dark = Rgb([60, 60, 60]);
        for x in 17..43 {
            crop.put_pixel(x, 30, dark);
            crop.put_pixel(x, 31, dark);
        }
        for d in 0..10 {
            for t in 0..2 {
                crop.put_pixel(17 + d + t, 30 - d, dark);
                crop.put_pixel(17 + d + t, 31 + d, dark);
            }
        }
        let crop = image::imageops::blur(&crop, 0.8);
        let tile = Mark {
            id: 1,
            light: true,
            area_px: 1500,
            bbox: [10, 10, 50, 50],
            centroid: [30.0, 30.0],
            panel: false,
        };
        let figures = figures_on(&crop, &tile);
        let figure = figures.first().expect("a figure at Otsu's cut");
        let shape = super::super::arrows::Shape {
            width: figure.width,
            height: figure.height,
            mask: &figure.mask,
        };
        let fit = shape.arrow_with(0.8, 1.15).expect("an arrow");
        assert_eq!(
            super::super::arrows::direction_of(fit.angle_deg, false, false),
            crate::cue::Direction::Left,
            "{fit:?}"
        );
    }

    #[test]
    fn a_plain_tile_has_no_figure() {
        let crop = RgbImage::from_pixel(40, 40, Rgb([200, 200, 200]));
        let tile = Mark {
            id: 1,
            light: true,
            area_px: 1600,
            bbox: [0, 0, 40, 40],
            centroid: [20.0, 20.0],
            panel: false,
        };
        assert!(figures_on(&crop, &tile).is_empty());
    }
}
