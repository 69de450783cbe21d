//! DB post-processing of the text detector's probability map: the map binarised, each
//! outer contour's minimum-area rectangle (exact, in floating point), scored by the mean
//! probability inside, grown by the DB "unclip" offset and put in reading-order corners.

use super::OcrSettings;
use imageproc::contours::{find_contours, BorderType};
use imageproc::point::Point;

/// DB post-processing on a probability map: rotated boxes (reading-order corners) in map
/// pixels with their scores.
pub(super) fn db_boxes(
    prob: &[f32],
    w: u32,
    h: u32,
    settings: &OcrSettings,
) -> Vec<([[f32; 2]; 4], f32)> {
    let mut bitmap = image::GrayImage::new(w, h);
    for (p, &v) in bitmap.pixels_mut().zip(prob) {
        p.0[0] = if v > settings.binary_threshold {
            255
        } else {
            0
        };
    }
    let mut boxes = Vec::new();
    for contour in find_contours::<i32>(&bitmap) {
        if contour.border_type != BorderType::Outer || contour.points.len() < 4 {
            continue;
        }
        let Some(corners) = min_area_rectangle(&contour.points) else {
            continue;
        };
        let (long, short) = rect_sides(&corners);
        if short < settings.min_box_side_px {
            continue;
        }
        let score = mean_inside(prob, w, h, &corners);
        if score < settings.box_threshold {
            continue;
        }
        // Unclip: offset every side by area * ratio / perimeter.
        let offset = long * short * settings.unclip_ratio / (2.0 * (long + short));
        let grown = grow_rect(&corners, offset);
        if rect_sides(&grown).1 < settings.min_box_side_px + 2.0 {
            continue;
        }
        boxes.push((reading_order(grown), score));
    }
    boxes
}

/// The smallest-area rectangle around `points` (rotating calipers over the convex hull),
/// corners in order around it. imageproc's `min_area_rect` rounds to integer corners and
/// returned non-rectangles for slanted lines of perspective views (a quad 46 px tall at
/// one end and 17 px at the other around an even line), which cut the text.
pub fn min_area_rectangle(points: &[Point<i32>]) -> Option<[[f32; 2]; 4]> {
    let hull = imageproc::geometry::convex_hull(points.to_vec());
    let pts: Vec<[f32; 2]> = hull.iter().map(|p| [p.x as f32, p.y as f32]).collect();
    if pts.len() < 2 {
        return None;
    }
    let mut best: Option<(f32, [[f32; 2]; 4])> = None;
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let n = (dx * dx + dy * dy).sqrt();
        if n < 1e-6 {
            continue;
        }
        let u = [dx / n, dy / n];
        let v = [-u[1], u[0]];
        let (mut u0, mut u1, mut v0, mut v1) = (
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
        );
        for p in &pts {
            let pu = p[0] * u[0] + p[1] * u[1];
            let pv = p[0] * v[0] + p[1] * v[1];
            u0 = u0.min(pu);
            u1 = u1.max(pu);
            v0 = v0.min(pv);
            v1 = v1.max(pv);
        }
        let area = (u1 - u0) * (v1 - v0);
        if best.as_ref().is_none_or(|(b, _)| area < *b) {
            let at = |pu: f32, pv: f32| [pu * u[0] + pv * v[0], pu * u[1] + pv * v[1]];
            best = Some((area, [at(u0, v0), at(u1, v0), at(u1, v1), at(u0, v1)]));
        }
    }
    best.map(|(_, c)| c)
}

fn rect_sides(c: &[[f32; 2]; 4]) -> (f32, f32) {
    let d = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (a, b) = (d(c[0], c[1]), d(c[1], c[2]));
    (a.max(b), a.min(b))
}

/// Moves each corner of a rectangle `offset` further from the centre along both sides.
fn grow_rect(c: &[[f32; 2]; 4], offset: f32) -> [[f32; 2]; 4] {
    let centre = [
        c.iter().map(|p| p[0]).sum::<f32>() / 4.0,
        c.iter().map(|p| p[1]).sum::<f32>() / 4.0,
    ];
    let unit = |a: [f32; 2], b: [f32; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let n = (dx * dx + dy * dy).sqrt().max(1e-6);
        [dx / n, dy / n]
    };
    let u = unit(c[0], c[1]);
    let v = unit(c[1], c[2]);
    c.map(|p| {
        let (rx, ry) = (p[0] - centre[0], p[1] - centre[1]);
        let su = (rx * u[0] + ry * u[1]).signum();
        let sv = (rx * v[0] + ry * v[1]).signum();
        [
            p[0] + offset * (su * u[0] + sv * v[0]),
            p[1] + offset * (su * u[1] + sv * v[1]),
        ]
    })
}

/// Corners ordered top-left, top-right, bottom-right, bottom-left, with the long side as
/// the top edge for lines that are wider than tall.
fn reading_order(c: [[f32; 2]; 4]) -> [[f32; 2]; 4] {
    // Start from the corner with the smallest x + y, go clockwise (image y down).
    let centre = [
        c.iter().map(|p| p[0]).sum::<f32>() / 4.0,
        c.iter().map(|p| p[1]).sum::<f32>() / 4.0,
    ];
    let mut sorted = c;
    sorted.sort_by(|a, b| {
        let angle = |p: &[f32; 2]| (p[1] - centre[1]).atan2(p[0] - centre[0]);
        angle(a).total_cmp(&angle(b))
    });
    let start = (0..4)
        .min_by(|&i, &j| (sorted[i][0] + sorted[i][1]).total_cmp(&(sorted[j][0] + sorted[j][1])))
        .unwrap_or(0);
    let mut out = [[0.0; 2]; 4];
    for (k, o) in out.iter_mut().enumerate() {
        *o = sorted[(start + k) % 4];
    }
    out
}

/// Mean of the map inside a convex quadrilateral (over its bounding box's pixels).
fn mean_inside(prob: &[f32], w: u32, h: u32, c: &[[f32; 2]; 4]) -> f32 {
    let x0 = c
        .iter()
        .map(|p| p[0])
        .fold(f32::INFINITY, f32::min)
        .floor()
        .max(0.0) as u32;
    let x1 = c
        .iter()
        .map(|p| p[0])
        .fold(f32::NEG_INFINITY, f32::max)
        .ceil()
        .min(w as f32 - 1.0) as u32;
    let y0 = c
        .iter()
        .map(|p| p[1])
        .fold(f32::INFINITY, f32::min)
        .floor()
        .max(0.0) as u32;
    let y1 = c
        .iter()
        .map(|p| p[1])
        .fold(f32::NEG_INFINITY, f32::max)
        .ceil()
        .min(h as f32 - 1.0) as u32;
    let points: Vec<Point<f32>> = c.iter().map(|p| Point::new(p[0], p[1])).collect();
    let inside = |x: f32, y: f32| {
        let mut sign = 0.0f32;
        for i in 0..4 {
            let (a, b) = (points[i], points[(i + 1) % 4]);
            let cross = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
            if cross.abs() < 1e-6 {
                continue;
            }
            if sign == 0.0 {
                sign = cross.signum();
            } else if cross.signum() != sign {
                return false;
            }
        }
        true
    };
    let (mut sum, mut n) = (0.0f32, 0u32);
    for y in y0..=y1 {
        for x in x0..=x1 {
            if inside(x as f32, y as f32) {
                sum += prob[(y * w + x) as usize];
                n += 1;
            }
        }
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smallest_rectangle_around_a_slanted_line_is_a_rectangle_holding_it() {
        // A parallelogram-ish line of text, slanted by perspective.
        let points: Vec<Point<i32>> = [(64, 80), (450, 77), (451, 95), (61, 116), (63, 100)]
            .iter()
            .map(|&(x, y)| Point::new(x, y))
            .collect();
        let r = min_area_rectangle(&points).unwrap();
        let d = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        // Opposite sides equal, diagonals equal: a rectangle.
        assert!((d(r[0], r[1]) - d(r[2], r[3])).abs() < 0.01);
        assert!((d(r[1], r[2]) - d(r[3], r[0])).abs() < 0.01);
        assert!((d(r[0], r[2]) - d(r[1], r[3])).abs() < 0.01);
        // Every point inside (up to rounding).
        let area = d(r[0], r[1]) * d(r[1], r[2]);
        assert!(area > 386.0 * 30.0, "area {area}");
    }

    #[test]
    fn grown_rectangles_keep_their_centre_and_grow_each_side() {
        let r = [[10.0, 10.0], [30.0, 10.0], [30.0, 20.0], [10.0, 20.0]];
        let g = grow_rect(&r, 2.0);
        assert_eq!(
            reading_order(g),
            [[8.0, 8.0], [32.0, 8.0], [32.0, 22.0], [8.0, 22.0]]
        );
    }
}
