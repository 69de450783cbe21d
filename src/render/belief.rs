//! `mission --render-belief`: how localization narrowed. One small panel per belief update
//! (up to eleven, up to and just past the moment it localized): the floor plan with each
//! node shaded by the mass on it, the top hypothesis ringed, where the robot truly was;
//! then one panel of the robot's own topo-semantic map in its odometry frame (the
//! junctions it recognised, the ways it saw, took and found blocked, the signs it read).

use super::layout::{
    draw_legend, draw_scale_bar, legend_width_px, route_bounds, LabelPlacer, LegendMark,
};
use super::{with_canvas, RenderError, CORRIDOR_RGB, READ_RGB};
use crate::floorplan::FloorPlan;
use crate::mission::report::MissionReport;
use crate::mission::BeliefSnapshot;
use crate::topomap::belief::LOCALIZED_THRESHOLD;
use crate::topomap::{TopoMap, TopoNode};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const PANEL_PX: (u32, u32) = (440, 360);
const COLUMNS: usize = 4;
const MAX_BELIEF_PANELS: usize = 11;
const MASS_RGB: RGBColor = RGBColor(30, 60, 200);
const TOP_RGB: RGBColor = RGBColor(220, 30, 30);
/// The band under the panels that holds the legends (never over a panel).
const LEGEND_BAND_PX: u32 = 128;
const JUNCTION_RGB: RGBColor = RGBColor(60, 60, 60);
const WAY_SEEN_RGB: RGBColor = RGBColor(150, 150, 150);
const WAY_BLOCKED_RGB: RGBColor = RGBColor(220, 30, 30);
const KEYFRAMES_RGB: RGBColor = RGBColor(200, 120, 120);

/// What the belief panels' marks mean.
const BELIEF_LEGEND: [(LegendMark, &str); 3] = [
    (LegendMark::Dot(MASS_RGB, 5), "belief: mass on a node"),
    (LegendMark::Ring(TOP_RGB), "top hypothesis"),
    (LegendMark::Triangle(BLACK), "where it truly was"),
];

/// What the robot's own map's marks mean.
const OWN_MAP_LEGEND: [(LegendMark, &str); 6] = [
    (
        LegendMark::Dot(JUNCTION_RGB, 4),
        "own map: junction (bigger: visited more)",
    ),
    (LegendMark::Line(KEYFRAMES_RGB), "its path by odometry"),
    (LegendMark::Line(READ_RGB), "way taken"),
    (LegendMark::Line(WAY_SEEN_RGB), "way seen, not taken"),
    (LegendMark::Line(WAY_BLOCKED_RGB), "way found blocked"),
    (
        LegendMark::Square(READ_RGB),
        "sign read (with the places it named)",
    ),
];

/// Draws the belief panels and the robot's own map to `.svg` or `.png`.
pub fn render_belief(
    plan: &FloorPlan,
    report: &MissionReport,
    snapshots: &[BeliefSnapshot],
    topomap: &TopoMap,
    path: &Path,
) -> Result<(), RenderError> {
    let chosen = choose_snapshots(snapshots, MAX_BELIEF_PANELS);
    let panels = chosen.len() + 1;
    let rows = panels.div_ceil(COLUMNS);
    let columns = panels.min(COLUMNS);
    let size = (
        PANEL_PX.0 * columns as u32,
        PANEL_PX.1 * rows as u32 + 40 + LEGEND_BAND_PX,
    );
    with_canvas(
        path,
        size,
        |root| draw(root, plan, report, &chosen, topomap, (rows, columns)),
        |root| draw(root, plan, report, &chosen, topomap, (rows, columns)),
    )
}

/// The updates worth a panel: all of them up to the first at or above the localization
/// threshold and one after it, thinned evenly (first and last kept) to at most `max`.
pub fn choose_snapshots(snapshots: &[BeliefSnapshot], max: usize) -> Vec<&BeliefSnapshot> {
    let localized_at = snapshots.iter().position(|s| {
        s.node_mass
            .first()
            .is_some_and(|&(_, p)| p >= LOCALIZED_THRESHOLD)
    });
    let end = match localized_at {
        Some(i) => (i + 2).min(snapshots.len()),
        None => snapshots.len(),
    };
    let span = &snapshots[..end];
    if span.len() <= max || max < 2 {
        return span.iter().take(max.max(1)).collect();
    }
    (0..max)
        .map(|k| &span[k * (span.len() - 1) / (max - 1)])
        .collect()
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &FloorPlan,
    report: &MissionReport,
    chosen: &[&BeliefSnapshot],
    topomap: &TopoMap,
    (rows, columns): (usize, usize),
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (title_area, rest) = root.split_vertically(40);
    let (_, height) = rest.dim_in_pixel();
    let (body, band) = rest.split_vertically(height.saturating_sub(LEGEND_BAND_PX));
    let shown = if chosen.len() < report.belief.len() {
        format!(", {} of them drawn", chosen.len())
    } else {
        String::new()
    };
    title_area
        .draw(&Text::new(
            format!(
                "{}: belief over the floor plan, goal {:?} ({}), {} updates{shown}",
                plan.name,
                report.goal,
                report.stop_reason,
                report.belief.len()
            ),
            (10, 10),
            ("sans-serif", 18).into_font(),
        ))
        .map_err(err)?;
    let cells = body.split_evenly((rows, columns));
    let (x0, x1, y0, y1) = route_bounds(plan);
    for (cell, snapshot) in cells.iter().zip(chosen) {
        draw_belief_panel(cell, plan, snapshot, (x0, x1, y0, y1))?;
    }
    // Both legends side by side in the band under the panels.
    let (bx, by) = band.get_base_pixel();
    let (_, bh) = band.dim_in_pixel();
    let first_w = legend_width_px(&BELIEF_LEGEND) + 6;
    draw_legend(
        root,
        [bx, by, bx + first_w + 6, by + bh as i32],
        &BELIEF_LEGEND,
    )?;
    let second_w = legend_width_px(&OWN_MAP_LEGEND) + 6;
    let second_x = bx + first_w + 20;
    draw_legend(
        root,
        [second_x, by, second_x + second_w + 6, by + bh as i32],
        &OWN_MAP_LEGEND,
    )?;
    if let Some(cell) = cells.get(chosen.len()) {
        draw_own_map(cell, topomap)?;
    }
    Ok(())
}

fn draw_belief_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    plan: &FloorPlan,
    snapshot: &BeliefSnapshot,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let top = snapshot.node_mass.first().copied();
    // The level shown: where the robot truly was, else where the top hypothesis is.
    let level = snapshot
        .true_pose
        .map(|p| p.level)
        .or(top.map(|(n, _)| plan.nodes[n].level))
        .unwrap_or(0);
    let on_level: f64 = snapshot
        .node_mass
        .iter()
        .filter(|(n, _)| plan.nodes[*n].level == level)
        .map(|(_, p)| p)
        .sum();
    let total: f64 = snapshot.node_mass.iter().map(|(_, p)| p).sum();
    let mut title = format!(
        "t {:.0} s, {} sign{} read, top p {:.2}",
        snapshot.t_s,
        snapshot.signs_read,
        if snapshot.signs_read == 1 { "" } else { "s" },
        top.map(|t| t.1).unwrap_or(0.0)
    );
    if total - on_level > 0.01 {
        title.push_str(&format!(
            " (level {level}; {:.2} elsewhere)",
            total - on_level
        ));
    }
    let chart = ChartBuilder::on(cell)
        .margin(8)
        .caption(title, ("sans-serif", 12))
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let plot = chart.plotting_area();
    plot.fill(&RGBColor(250, 250, 250)).map_err(err)?;
    for pts in super::layout::corridors_on_level(plan, level) {
        plot.draw(&PathElement::new(pts, CORRIDOR_RGB.stroke_width(2)))
            .map_err(err)?;
    }
    let peak = top.map(|t| t.1).unwrap_or(1.0).max(1e-9);
    // Least probable first, so the strong ones are drawn on top.
    for &(n, p) in snapshot.node_mass.iter().rev() {
        let node = &plan.nodes[n];
        if node.level != level {
            continue;
        }
        let share = (p / peak).clamp(0.0, 1.0);
        let radius = 2 + (10.0 * share.sqrt()).round() as i32;
        plot.draw(&Circle::new(
            (node.x_m, node.y_m),
            radius,
            MASS_RGB.mix(0.25 + 0.75 * share).filled(),
        ))
        .map_err(err)?;
    }
    if let Some((n, _)) = top {
        let node = &plan.nodes[n];
        if node.level == level {
            plot.draw(&Circle::new(
                (node.x_m, node.y_m),
                14,
                TOP_RGB.stroke_width(2),
            ))
            .map_err(err)?;
        }
    }
    if let Some(p) = snapshot.true_pose.filter(|p| p.level == level) {
        plot.draw(&TriangleMarker::new((p.x_m, p.y_m), 7, BLACK.filled()))
            .map_err(err)?;
    }
    Ok(())
}

fn draw_own_map<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    topomap: &TopoMap,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut points: Vec<(f64, f64)> = topomap
        .junctions
        .junctions
        .iter()
        .map(|j| (j.x_m, j.y_m))
        .collect();
    for node in topomap.graph.node_weights() {
        match node {
            TopoNode::Keyframe { odometry, .. } => points.push((odometry.x_m, odometry.y_m)),
            TopoNode::Sign { viewpoint, .. } => points.push((viewpoint.x_m, viewpoint.y_m)),
            TopoNode::Place { .. } => {}
        }
    }
    let finite = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in finite {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-10.0, 10.0, -10.0, 10.0);
    }
    // Same scale on both axes, so corridors keep their angles.
    let half = ((x1 - x0).max(y1 - y0) / 2.0 + 4.0).max(5.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let chart = ChartBuilder::on(cell)
        .margin(8)
        .caption("the robot's own map (odometry frame)", ("sans-serif", 12))
        .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
        .map_err(err)?;
    let plot = chart.plotting_area();
    plot.fill(&RGBColor(250, 250, 250)).map_err(err)?;
    let mut path: Vec<(f64, f64)> = Vec::new();
    for node in topomap.graph.node_weights() {
        if let TopoNode::Keyframe { odometry, .. } = node {
            path.push((odometry.x_m, odometry.y_m));
        }
    }
    plot.draw(&PathElement::new(path, KEYFRAMES_RGB.stroke_width(1)))
        .map_err(err)?;
    let junctions = &topomap.junctions.junctions;
    for j in junctions {
        for way in &j.ways {
            let colour = if way.blocked {
                WAY_BLOCKED_RGB
            } else if way.taken > 0 {
                READ_RGB
            } else {
                WAY_SEEN_RGB
            };
            if let Some(next) = way.leads_to.and_then(|k| junctions.get(k)) {
                plot.draw(&PathElement::new(
                    vec![(j.x_m, j.y_m), (next.x_m, next.y_m)],
                    colour.mix(0.6).stroke_width(2),
                ))
                .map_err(err)?;
            } else if let Some(b) = way.bearing_deg {
                let b = b.to_radians();
                plot.draw(&PathElement::new(
                    vec![
                        (j.x_m, j.y_m),
                        (j.x_m + 2.5 * b.cos(), j.y_m + 2.5 * b.sin()),
                    ],
                    colour.stroke_width(2),
                ))
                .map_err(err)?;
            }
        }
        plot.draw(&Circle::new(
            (j.x_m, j.y_m),
            3 + j.visits.min(5) as i32,
            JUNCTION_RGB.filled(),
        ))
        .map_err(err)?;
    }
    let (xr, yr) = plot.get_pixel_range();
    let area = [xr.start, yr.start, xr.end, yr.end];
    let mut placer = LabelPlacer::new(area);
    // A scale (the frame is metric, both axes alike) and the frame's axes: the
    // odometry frame has no north, so its +x and +y are drawn where a map's north goes.
    let px_per_m =
        (chart.backend_coord(&(cx + 1.0, cy)).0 - chart.backend_coord(&(cx, cy)).0).abs() as f64;
    // The cell draws in its own pixels; the placer works in the canvas's.
    let (base_x, base_y) = cell.get_base_pixel();
    let local = [
        area[0] - base_x,
        area[1] - base_y,
        area[2] - base_x,
        area[3] - base_y,
    ];
    let to_canvas = |b: [i32; 4]| [b[0] + base_x, b[1] + base_y, b[2] + base_x, b[3] + base_y];
    placer.reserve(to_canvas(draw_scale_bar(cell, local, px_per_m)?));
    placer.reserve(to_canvas(draw_frame_axes(cell, local)?));
    for s in topomap.graph.node_indices() {
        let TopoNode::Sign { viewpoint, .. } = &topomap.graph[s] else {
            continue;
        };
        plot.draw(&Rectangle::new(
            [
                (viewpoint.x_m - 0.4, viewpoint.y_m - 0.4),
                (viewpoint.x_m + 0.4, viewpoint.y_m + 0.4),
            ],
            READ_RGB.filled(),
        ))
        .map_err(err)?;
        let names: Vec<String> = topomap
            .graph
            .neighbors(s)
            .filter_map(|p| match &topomap.graph[p] {
                TopoNode::Place { name, .. } => Some(name.clone()),
                _ => None,
            })
            .take(2)
            .collect();
        if names.is_empty() {
            continue;
        }
        let text = names.join(", ");
        let anchor = chart.backend_coord(&(viewpoint.x_m, viewpoint.y_m));
        if let Some(corner) = placer.place(anchor, &text, 10.0) {
            cell.draw(&Text::new(
                text,
                (
                    corner.0 - cell.get_base_pixel().0,
                    corner.1 - cell.get_base_pixel().1,
                ),
                ("sans-serif", 10).into_font().color(&READ_RGB),
            ))
            .map_err(err)?;
        }
    }
    Ok(())
}

/// The odometry frame's +x and +y arrows at the top right of `area` (pixels); returns the
/// box they take.
fn draw_frame_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: [i32; 4],
) -> Result<[i32; 4], String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let (ox, oy) = (area[2] - 46, area[1] + 44);
    let arm = 26;
    for (tip, label, at) in [
        ((ox + arm, oy), "+x", (ox + arm + 3, oy - 6)),
        ((ox, oy - arm), "+y", (ox - 6, oy - arm - 16)),
    ] {
        root.draw(&PathElement::new(
            vec![(ox, oy), tip],
            BLACK.stroke_width(2),
        ))
        .map_err(e)?;
        root.draw(&Circle::new(tip, 3, BLACK.filled())).map_err(e)?;
        root.draw(&Text::new(label, at, ("sans-serif", 11).into_font()))
            .map_err(e)?;
    }
    Ok([ox - 10, oy - arm - 18, ox + arm + 20, oy + 4])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(t_s: f64, top: f64) -> BeliefSnapshot {
        BeliefSnapshot {
            t_s,
            signs_read: 0,
            node_mass: vec![(0, top)],
            true_pose: None,
        }
    }

    #[test]
    fn panels_run_to_just_past_localization_and_are_thinned_evenly() {
        let mut s: Vec<BeliefSnapshot> = (0..30).map(|i| snapshot(i as f64, 0.1)).collect();
        s[20].node_mass[0].1 = 0.95;
        let chosen = choose_snapshots(&s, 11);
        assert_eq!(chosen.len(), 11);
        assert_eq!(chosen[0].t_s, 0.0);
        assert_eq!(chosen[10].t_s, 21.0);
        assert!(chosen.windows(2).all(|w| w[0].t_s < w[1].t_s));
        let few = choose_snapshots(&s[..3], 11);
        assert_eq!(few.len(), 3);
        assert!(choose_snapshots(&[], 11).is_empty());
    }
}
