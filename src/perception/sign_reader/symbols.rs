//! Pictograms by template: a tile (square or disc) with a figure cut out of it is compared,
//! on a 24 x 24 grid over the tile, with the figure of every pictogram class the simulator
//! draws. This covers the classes of [`crate::board_drawing::Pictogram`] as drawn here; real
//! signs draw the same classes in many other ways, which this does not claim to read.

use super::arrows::{mask_iou, Shape};
use crate::board_drawing::{draw_pictogram, Pictogram};
use image::{Rgb, RgbImage};

const GRID: u32 = 24;
/// The least overlap with a template, and the least lead over the second best.
const MIN_IOU: f32 = 0.4;
const MIN_LEAD: f32 = 0.06;

struct Template {
    pictogram: Pictogram,
    figure: Vec<bool>,
}

fn templates() -> &'static [Template] {
    static T: std::sync::OnceLock<Vec<Template>> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let mut out = Vec::new();
        for round in [false, true] {
            for p in Pictogram::ALL {
                let size = 96;
                let pad = 16;
                let side = size as u32 + 2 * pad;
                let background = Rgb([255, 0, 0]);
                let mut image = RgbImage::from_pixel(side, side, background);
                let (tile, ink) = (Rgb([255, 255, 255]), Rgb([0, 0, 0]));
                draw_pictogram(
                    &mut image,
                    p,
                    pad as i32,
                    (side / 2) as i32,
                    size,
                    [tile, ink],
                    round,
                );
                // The tile's box: everything that is not background.
                let on_tile: Vec<bool> = image.pixels().map(|q| *q != background).collect();
                let (x0, y0, x1, y1) = bounds(&on_tile, side);
                let mut figure = Vec::new();
                for y in y0..y1 {
                    for x in x0..x1 {
                        figure.push(*image.get_pixel(x, y) == ink);
                    }
                }
                let shape = Shape {
                    width: x1 - x0,
                    height: y1 - y0,
                    mask: &figure,
                };
                out.push(Template {
                    pictogram: p,
                    figure: shape.resampled(GRID),
                });
            }
        }
        out
    })
}

fn bounds(mask: &[bool], w: u32) -> (u32, u32, u32, u32) {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (i, &on) in mask.iter().enumerate() {
        if on {
            let (x, y) = (i as u32 % w, i as u32 / w);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
        }
    }
    (x0.min(x1), y0.min(y1), x1, y1)
}

/// The pictogram whose figure best matches `figure` (a mask over the tile's box), and the
/// overlap, when it is clear enough.
pub(crate) fn classify(figure: &Shape) -> Option<(Pictogram, f32)> {
    let grid = figure.resampled(GRID);
    let mut scored: Vec<(Pictogram, f32)> = templates()
        .iter()
        .map(|t| (t.pictogram, mask_iou(&grid, &t.figure)))
        .collect();
    scored.sort_by(|a, b| b.1.total_cmp(&a.1));
    let (best, iou) = *scored.first()?;
    tracing::debug!("pictogram scores {:?}", &scored[..scored.len().min(3)]);
    let second = scored.iter().find(|(p, _)| *p != best).map_or(0.0, |s| s.1);
    (iou >= MIN_IOU && iou - second >= MIN_LEAD).then_some((best, iou))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_drawn_pictogram_is_classified_as_itself_on_any_colours() {
        for round in [false, true] {
            for p in Pictogram::ALL {
                let (tile, ink) = (Rgb([250, 204, 20]), Rgb([22, 22, 22]));
                let mut image = RgbImage::from_pixel(90, 90, ink);
                draw_pictogram(&mut image, p, 15, 45, 60, [tile, ink], round);
                let on_tile: Vec<bool> = image.pixels().map(|q| *q == tile).collect();
                let (x0, y0, x1, y1) = bounds(&on_tile, 90);
                let mut figure = Vec::new();
                for y in y0..y1 {
                    for x in x0..x1 {
                        // Inside the tile's box, not tile colour, and not the outside
                        // corners of a disc.
                        let inside = {
                            let (cx, cy) = ((x0 + x1) as f32 / 2.0, (y0 + y1) as f32 / 2.0);
                            !round
                                || ((x as f32 - cx).hypot(y as f32 - cy)
                                    < (x1 - x0) as f32 / 2.0 - 1.0)
                        };
                        figure.push(inside && *image.get_pixel(x, y) == ink);
                    }
                }
                let shape = Shape {
                    width: x1 - x0,
                    height: y1 - y0,
                    mask: &figure,
                };
                let got = classify(&shape).map(|c| c.0);
                assert_eq!(got, Some(p), "round {round}");
            }
        }
    }
}
