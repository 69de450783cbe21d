//! What every picture shares: label placement that keeps text off other text and inside
//! the canvas, a scale bar, a legend, and bounds taken from the route graph.

use crate::floorplan::FloorPlan;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A box on the canvas, pixels: left, top, right, bottom.
pub(crate) type PixelBox = [i32; 4];

/// The width and height a text of `size_px` takes, from the bundled font's advances
/// (DejaVu Sans Bold averages about 0.62 em per character).
pub(crate) fn text_box_px(text: &str, size_px: f64) -> (i32, i32) {
    let chars = text.chars().count() as f64;
    (
        (chars * size_px * 0.62).ceil() as i32,
        (size_px * 1.15).ceil() as i32,
    )
}

/// Places labels greedily: each at the first spot around its anchor that leaves the canvas
/// area and every label placed before it untouched; a label with no such spot is left out
/// (and counted), so nothing is drawn over anything else.
pub(crate) struct LabelPlacer {
    area: PixelBox,
    taken: Vec<PixelBox>,
    pub left_out: usize,
}

impl LabelPlacer {
    pub(crate) fn new(area: PixelBox) -> LabelPlacer {
        LabelPlacer {
            area,
            taken: Vec::new(),
            left_out: 0,
        }
    }

    /// Marks a box as used (a legend, a title) so no label lands on it.
    pub(crate) fn reserve(&mut self, b: PixelBox) {
        self.taken.push(b);
    }

    /// Marks a drawn line (pixels) as used, `half_width_px` either side, so that no label
    /// is printed under the path it explains.
    pub(crate) fn reserve_polyline(&mut self, points: &[(i32, i32)], half_width_px: i32) {
        for pair in points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let steps = ((a.0 - b.0).abs().max((a.1 - b.1).abs()) + 2) / 3;
            let steps = steps.max(1);
            for i in 0..=steps {
                let x = a.0 + (b.0 - a.0) * i / steps;
                let y = a.1 + (b.1 - a.1) * i / steps;
                self.reserve([
                    x - half_width_px,
                    y - half_width_px,
                    x + half_width_px,
                    y + half_width_px,
                ]);
            }
        }
        if let [only] = points {
            self.reserve_marker(*only, half_width_px);
        }
    }

    /// Marks a marker (a dot, a square, a cross) of `radius_px` around `at` as used.
    pub(crate) fn reserve_marker(&mut self, at: (i32, i32), radius_px: i32) {
        self.reserve([
            at.0 - radius_px,
            at.1 - radius_px,
            at.0 + radius_px,
            at.1 + radius_px,
        ]);
    }

    /// Whether `b` is free: inside the area and over nothing placed or reserved.
    pub(crate) fn is_free(&self, b: &PixelBox) -> bool {
        b[0] >= self.area[0]
            && b[1] >= self.area[1]
            && b[2] <= self.area[2]
            && b[3] <= self.area[3]
            && !self.taken.iter().any(|t| overlaps(t, b))
    }

    /// The top-left corner for `text` near `anchor`, or `None` when every spot is taken.
    pub(crate) fn place(
        &mut self,
        anchor: (i32, i32),
        text: &str,
        size_px: f64,
    ) -> Option<(i32, i32)> {
        let (w, h) = text_box_px(text, size_px);
        let (ax, ay) = anchor;
        let gap = 6;
        // Right, left, above, below, then the diagonals, then farther out each way.
        let mut candidates = vec![
            (ax + gap, ay - h / 2),
            (ax - gap - w, ay - h / 2),
            (ax - w / 2, ay - gap - h),
            (ax - w / 2, ay + gap),
            (ax + gap, ay - gap - h),
            (ax + gap, ay + gap),
            (ax - gap - w, ay - gap - h),
            (ax - gap - w, ay + gap),
        ];
        for k in 2..=4 {
            candidates.extend([
                (ax - w / 2, ay - k * gap - (k - 1) * h),
                (ax - w / 2, ay + k * gap + (k - 2) * h),
                (ax + k * gap, ay - k * gap - h),
                (ax + k * gap, ay + k * gap),
                (ax - k * gap - w, ay - k * gap - h),
                (ax - k * gap - w, ay + k * gap),
            ]);
        }
        for (x, y) in candidates {
            let b = [x, y, x + w, y + h];
            if self.is_free(&b) {
                self.taken.push(b);
                return Some((x, y));
            }
        }
        self.left_out += 1;
        None
    }
}

fn overlaps(a: &PixelBox, b: &PixelBox) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// A round scale-bar length near `target_m`: 1, 2 or 5 times a power of ten.
pub(crate) fn nice_length_m(target_m: f64) -> f64 {
    if !(target_m.is_finite() && target_m > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(target_m.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * power)
        .find(|&len| len <= target_m)
        .unwrap_or(power)
}

/// Draws a scale bar of a round length at the bottom left of `area` (pixels).
pub(crate) fn draw_scale_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: PixelBox,
    px_per_m: f64,
) -> Result<PixelBox, String> {
    let length_m = nice_length_m(120.0 / px_per_m.max(1e-9));
    let length_px = (length_m * px_per_m).round() as i32;
    let (x, y) = (area[0] + 12, area[3] - 14);
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.draw(&PathElement::new(
        vec![
            (x, y - 5),
            (x, y),
            (x + length_px, y),
            (x + length_px, y - 5),
        ],
        BLACK.stroke_width(2),
    ))
    .map_err(e)?;
    let label = format!("{} m", format_length(length_m));
    root.draw(&Text::new(
        label.clone(),
        (x, y - 20),
        ("sans-serif", 12).into_font(),
    ))
    .map_err(e)?;
    let (w, _) = text_box_px(&label, 12.0);
    Ok([x - 2, y - 22, x + length_px.max(w) + 2, y + 2])
}

fn format_length(m: f64) -> String {
    if m >= 1.0 {
        format!("{m:.0}")
    } else {
        format!("{m}")
    }
}

/// One legend line: how the thing is drawn and what it means.
pub(crate) enum LegendMark {
    Triangle(RGBColor),
    Dot(RGBColor, i32),
    Square(RGBColor),
    Line(RGBColor),
    Cross(RGBColor),
    Ring(RGBColor),
}

/// The width in pixels a legend of `entries` takes (mark, gap, text, margins).
pub(crate) fn legend_width_px(entries: &[(LegendMark, &str)]) -> i32 {
    let widest = entries
        .iter()
        .map(|(_, t)| text_box_px(t, 12.0).0)
        .max()
        .unwrap_or(0);
    34 + widest + 8
}

/// Draws a legend box in the top-right corner of `area`; returns the box it took.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: PixelBox,
    entries: &[(LegendMark, &str)],
) -> Result<PixelBox, String> {
    let size = 12.0;
    let row = 18;
    let w = legend_width_px(entries);
    let h = row * entries.len() as i32 + 8;
    let (x0, y0) = (area[2] - w - 6, area[1] + 6);
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(e)?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))
    .map_err(e)?;
    for (i, (mark, text)) in entries.iter().enumerate() {
        let cy = y0 + 4 + row * i as i32 + row / 2;
        let cx = x0 + 16;
        match mark {
            LegendMark::Triangle(c) => root.draw(&TriangleMarker::new((cx, cy), 7, c.filled())),
            LegendMark::Dot(c, r) => root.draw(&Circle::new((cx, cy), *r, c.filled())),
            LegendMark::Square(c) => root.draw(&Rectangle::new(
                [(cx - 5, cy - 5), (cx + 5, cy + 5)],
                c.filled(),
            )),
            LegendMark::Line(c) => root.draw(&PathElement::new(
                vec![(cx - 10, cy), (cx + 10, cy)],
                c.stroke_width(2),
            )),
            LegendMark::Cross(c) => root.draw(&Cross::new((cx, cy), 5, c.stroke_width(2))),
            LegendMark::Ring(c) => root.draw(&Circle::new((cx, cy), 7, c.stroke_width(2))),
        }
        .map_err(e)?;
        root.draw(&Text::new(
            text.to_string(),
            (x0 + 32, cy - 7),
            ("sans-serif", size).into_font(),
        ))
        .map_err(e)?;
    }
    Ok([x0, y0, x0 + w, y0 + h])
}

/// The extent (x0, x1, y0, y1, metres) of the route graph: the nodes with walkable edges
/// and the edges' polylines, padded. Geo-referenced graphs carry stray features (a "world"
/// node at (0, 0) beside a campus in UTM coordinates); they are not part of the route graph
/// and would shrink the drawing to a strip.
pub(crate) fn route_bounds(plan: &FloorPlan) -> (f64, f64, f64, f64) {
    let mut points: Vec<(f64, f64)> = plan
        .route_nodes()
        .map(|n| (plan.nodes[n].x_m, plan.nodes[n].y_m))
        .collect();
    for e in plan.edges.iter().filter(|e| e.walkable) {
        points.extend(e.points.iter().map(|p| (p[0], p[1])));
    }
    if points.is_empty() {
        points = plan.nodes.iter().map(|n| (n.x_m, n.y_m)).collect();
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points
        .into_iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
    {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return (-10.0, 10.0, -10.0, 10.0);
    }
    let pad = ((x1 - x0).max(y1 - y0) * 0.06).max(2.0);
    (x0 - pad, x1 + pad, y0 - pad, y1 + pad)
}

/// The polylines of the walkable corridors touching `level` (a lift or stairs edge shows
/// on both of its levels).
pub(crate) fn corridors_on_level(
    plan: &FloorPlan,
    level: i64,
) -> impl Iterator<Item = Vec<(f64, f64)>> + '_ {
    plan.edges
        .iter()
        .filter(|e| e.walkable)
        .filter_map(move |e| {
            let a = plan.node_index(e.start_id)?;
            let b = plan.node_index(e.end_id)?;
            (plan.nodes[a].level == level || plan.nodes[b].level == level)
                .then(|| e.points.iter().map(|p| (p[0], p[1])).collect())
        })
}

/// The levels the route graph is on, in order (a level holding only stray points gets no
/// panel).
pub(crate) fn route_levels(plan: &FloorPlan) -> Vec<i64> {
    let mut levels: Vec<i64> = plan.route_nodes().map(|n| plan.nodes[n].level).collect();
    if levels.is_empty() {
        levels = plan.nodes.iter().map(|n| n.level).collect();
    }
    levels.sort_unstable();
    levels.dedup();
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_never_overlap_and_stay_inside() {
        let mut placer = LabelPlacer::new([0, 0, 300, 200]);
        let mut boxes = Vec::new();
        for i in 0..40 {
            let anchor = (150 + (i % 5) * 3, 100 + (i % 3) * 2);
            if let Some((x, y)) = placer.place(anchor, "Day Surgery", 12.0) {
                let (w, h) = text_box_px("Day Surgery", 12.0);
                boxes.push([x, y, x + w, y + h]);
            }
        }
        assert!(!boxes.is_empty() && placer.left_out > 0);
        for (i, a) in boxes.iter().enumerate() {
            assert!(a[0] >= 0 && a[1] >= 0 && a[2] <= 300 && a[3] <= 200);
            for b in &boxes[i + 1..] {
                assert!(!overlaps(a, b), "{a:?} and {b:?} overlap");
            }
        }
    }

    #[test]
    fn scale_bar_lengths_are_round() {
        assert_eq!(nice_length_m(7.3), 5.0);
        assert_eq!(nice_length_m(23.0), 20.0);
        assert_eq!(nice_length_m(140.0), 100.0);
        assert_eq!(nice_length_m(0.3), 0.2);
        assert_eq!(nice_length_m(f64::NAN), 1.0);
    }
}
