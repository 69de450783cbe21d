//! Pictures: a mission on its floor plan (one panel per level: corridors, places, boards,
//! the path, where each sign was read and what the robot read there), the belief as it
//! narrowed (`belief`), and bench results (`bench_plot`). SVG and PNG carry the same text:
//! the bundled font is registered with plotters (`crate::font`).

pub mod belief;
pub mod bench_plot;
pub(crate) mod layout;

use crate::cue::Cue;
use crate::floorplan::FloorPlan;
use crate::mission::report::MissionReport;
use crate::mission::SignObservation;
use layout::{
    draw_legend, draw_scale_bar, legend_width_px, route_bounds, route_levels, LabelPlacer,
    LegendMark,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("unsupported picture format {0:?} (use .svg or .png)")]
    Format(String),
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error(transparent)]
    Font(#[from] crate::font::BadBundledFont),
}

pub(crate) const GOAL_RGB: RGBColor = RGBColor(200, 0, 160);
pub(crate) const PLACE_RGB: RGBColor = RGBColor(40, 70, 200);
pub(crate) const READ_RGB: RGBColor = RGBColor(0, 150, 0);
pub(crate) const UNREAD_RGB: RGBColor = RGBColor(240, 140, 0);
pub(crate) const CORRIDOR_RGB: RGBColor = RGBColor(190, 190, 190);
pub(crate) const PATH_RGB: RGBColor = RGBColor(220, 30, 30);
/// The arrow of a reading the robot followed.
pub(crate) const FOLLOWED_RGB: RGBColor = RGBColor(0, 0, 0);

/// The picture format a path asks for.
pub(crate) enum PictureFormat {
    Svg,
    Png,
}

pub(crate) fn picture_format(path: &Path) -> Result<PictureFormat, RenderError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "svg" => Ok(PictureFormat::Svg),
        "png" => Ok(PictureFormat::Png),
        other => Err(RenderError::Format(other.to_string())),
    }
}

/// Runs `draw` on an SVG or PNG canvas of `size` at `path`, with the font registered.
pub(crate) fn with_canvas(
    path: &Path,
    size: (u32, u32),
    draw_svg: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
    draw_png: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<(), RenderError> {
    let format = picture_format(path)?;
    crate::font::register_for_plots()?;
    match format {
        PictureFormat::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw_svg(&root)?;
            root.present().map_err(|e| RenderError::Draw(e.to_string()))
        }
        PictureFormat::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw_png(&root)?;
            root.present().map_err(|e| RenderError::Draw(e.to_string()))
        }
    }
}

impl From<String> for RenderError {
    fn from(s: String) -> RenderError {
        RenderError::Draw(s)
    }
}

/// Renders a mission to `.svg` or `.png`.
pub fn render_mission(
    plan: &FloorPlan,
    report: &MissionReport,
    observations: &[SignObservation],
    path: &Path,
) -> Result<(), RenderError> {
    let levels = route_levels(plan);
    let size = picture_size(plan, levels.len());
    with_canvas(
        path,
        size,
        |root| draw(root, plan, report, observations, &levels),
        |root| draw(root, plan, report, observations, &levels),
    )
}

/// What the mission picture's marks mean, drawn beside the plan.
const LEGEND: [(LegendMark, &str); 9] = [
    (LegendMark::Triangle(BLACK), "start"),
    (LegendMark::Dot(GOAL_RGB, 6), "goal (the one reached)"),
    (LegendMark::Dot(PLACE_RGB, 4), "place"),
    (LegendMark::Square(READ_RGB), "sign read"),
    (LegendMark::Square(UNREAD_RGB), "sign not read"),
    (LegendMark::Cross(READ_RGB), "read from here: what it read"),
    (LegendMark::Line(FOLLOWED_RGB), "the arrow it followed"),
    (LegendMark::Line(PATH_RGB), "path driven"),
    (LegendMark::Ring(BLACK), "lift or stairs: to level N"),
];

/// The strip beside the panels that holds the legend.
fn legend_strip_px() -> u32 {
    legend_width_px(&LEGEND) as u32 + 20
}

fn picture_size(plan: &FloorPlan, levels: usize) -> (u32, u32) {
    let (x0, x1, y0, y1) = route_bounds(plan);
    let panel_w = 900.0;
    let panel_h = (panel_w * (y1 - y0) / (x1 - x0).max(1e-6)).clamp(300.0, 1400.0);
    (
        (panel_w as u32) * levels.max(1) as u32 + legend_strip_px(),
        panel_h as u32 + 60,
    )
}

/// The goal place the robot reached: of the places bearing the goal's name (a name on
/// several levels, "Toilets"), the one nearest where it stopped, on its level; without an
/// arrival, the one the goal's name finds.
fn goal_reached(plan: &FloorPlan, report: &MissionReport) -> Option<usize> {
    let named = plan.find_place(&report.goal).map(|(p, _)| p)?;
    let Some(end) = report.trajectory.last().filter(|_| report.success) else {
        return Some(named);
    };
    let name = crate::cue::normalize_place_name(&plan.places[named].name);
    (0..plan.places.len())
        .filter(|&p| crate::cue::normalize_place_name(&plan.places[p].name) == name)
        .filter(|&p| plan.nodes[plan.places[p].node].level == end[2] as i64)
        .min_by(|&a, &b| {
            let d = |p: usize| {
                let n = &plan.nodes[plan.places[p].node];
                (n.x_m - end[0]).hypot(n.y_m - end[1])
            };
            d(a).total_cmp(&d(b)).then(a.cmp(&b))
        })
        .or(Some(named))
}

/// Where the driven path changes level: the last point on the level left, the first on
/// the level reached, and the two levels, in order.
fn level_changes(trajectory: &[[f64; 3]]) -> Vec<([f64; 2], [f64; 2], i64, i64)> {
    trajectory
        .windows(2)
        .filter(|w| w[0][2] as i64 != w[1][2] as i64)
        .map(|w| {
            (
                [w[0][0], w[0][1]],
                [w[1][0], w[1][1]],
                w[0][2] as i64,
                w[1][2] as i64,
            )
        })
        .collect()
}

/// The rings of a level's panel where the path left it or came onto it, with their labels.
fn rides_on(changes: &[([f64; 2], [f64; 2], i64, i64)], level: i64) -> Vec<((f64, f64), String)> {
    let mut rides = Vec::new();
    for &(left, reached, from, to) in changes {
        let way = if to > from { "up" } else { "down" };
        if from == level {
            rides.push(((left[0], left[1]), format!("{way} to level {to}")));
        }
        if to == level {
            rides.push(((reached[0], reached[1]), format!("{way} from level {from}")));
        }
    }
    rides
}

/// What the robot read on a board, short enough for a label: up to three cues.
pub(crate) fn reading_label(cues: &[Cue]) -> String {
    let mut parts: Vec<String> = cues
        .iter()
        .take(3)
        .map(|c| {
            let dirs: Vec<String> = c.dir.iter().map(|d| d.to_string()).collect();
            format!("{} {}", c.place, dirs.join("/"))
        })
        .collect();
    if cues.len() > 3 {
        parts.push(format!("+{}", cues.len() - 3));
    }
    if parts.is_empty() {
        "(nothing read)".to_string()
    } else {
        parts.join("; ")
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &FloorPlan,
    report: &MissionReport,
    observations: &[SignObservation],
    levels: &[i64],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    // The legend beside the plan, never over it.
    let (width, _) = root.dim_in_pixel();
    let (plans, side) = root.split_horizontally(width.saturating_sub(legend_strip_px()));
    let (sx, sy) = side.get_pixel_range();
    draw_legend(root, [sx.start, sy.start + 30, sx.end - 4, sy.end], &LEGEND)?;
    let panels = plans.split_evenly((1, levels.len().max(1)));
    let (x0, x1, y0, y1) = route_bounds(plan);
    let goal_place = goal_reached(plan, report);
    let changes = level_changes(&report.trajectory);
    // A board counts as read when a viewpoint the robot truly read from is within 8 m of
    // it (observations carry tracker ids, not the plan's sign ids).
    let read: std::collections::BTreeSet<i64> = plan
        .signs
        .iter()
        .filter(|s| {
            observations.iter().any(|o| {
                o.true_pose
                    .is_some_and(|p| p.level == s.level && p.distance_to(s.x_m, s.y_m) <= 8.0)
            })
        })
        .map(|s| s.id)
        .collect();
    for (panel, &level) in panels.iter().zip(levels) {
        let title = format!(
            "{} level {} | goal {:?}: {} ({}), SPL {:.2}",
            plan.name,
            level,
            report.goal,
            if report.success { "success" } else { "failure" },
            report.stop_reason,
            report.spl
        );
        let mut builder = ChartBuilder::on(panel);
        builder.margin(10).caption(title, ("sans-serif", 16));
        let chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let area = [xr.start, yr.start, xr.end, yr.end];
        let px_per_m = (chart.backend_coord(&(x0 + 1.0, y0)).0 - chart.backend_coord(&(x0, y0)).0)
            .abs() as f64;
        let plot = chart.plotting_area();
        for wall in plan.walls.iter().filter(|w| w.level == level) {
            let pts: Vec<(f64, f64)> = wall.points.iter().map(|p| (p[0], p[1])).collect();
            plot.draw(&PathElement::new(pts, BLACK.stroke_width(2)))
                .map_err(err)?;
        }
        for pts in layout::corridors_on_level(plan, level) {
            plot.draw(&PathElement::new(pts, CORRIDOR_RGB.stroke_width(3)))
                .map_err(err)?;
        }
        for s in plan.signs.iter().filter(|s| s.level == level) {
            let colour = if read.contains(&s.id) {
                READ_RGB
            } else {
                UNREAD_RGB
            };
            let f = s.facing_deg.to_radians();
            let tip = (s.x_m + 2.0 * f.cos(), s.y_m + 2.0 * f.sin());
            plot.draw(&PathElement::new(
                vec![(s.x_m, s.y_m), tip],
                colour.stroke_width(2),
            ))
            .map_err(err)?;
            let (cx, cy) = chart.backend_coord(&(s.x_m, s.y_m));
            root.draw(&Rectangle::new(
                [(cx - 4, cy - 4), (cx + 4, cy + 4)],
                colour.filled(),
            ))
            .map_err(err)?;
        }
        let path: Vec<(f64, f64)> = report
            .trajectory
            .iter()
            .filter(|p| p[2] as i64 == level)
            .map(|p| (p[0], p[1]))
            .collect();
        if path.len() >= 2 {
            plot.draw(&PathElement::new(path, PATH_RGB.stroke_width(2)))
                .map_err(err)?;
        }
        for (i, p) in plan.places.iter().enumerate() {
            let n = &plan.nodes[p.node];
            if n.level != level {
                continue;
            }
            let (colour, radius) = if Some(i) == goal_place {
                (GOAL_RGB, 8)
            } else {
                (PLACE_RGB, 4)
            };
            plot.draw(&Circle::new((n.x_m, n.y_m), radius, colour.filled()))
                .map_err(err)?;
        }
        if let Some(first) = report.trajectory.first().filter(|p| p[2] as i64 == level) {
            plot.draw(&TriangleMarker::new(
                (first[0], first[1]),
                9,
                BLACK.filled(),
            ))
            .map_err(err)?;
        }
        // Where each sign was read (map frame, from the world's truth), with the cues as
        // arrows the way the robot read them.
        for o in observations {
            let Some(p) = o.true_pose.filter(|p| p.level == level) else {
                continue;
            };
            plot.draw(&Cross::new((p.x_m, p.y_m), 6, READ_RGB.stroke_width(2)))
                .map_err(err)?;
            let turn = p.heading_rad - o.pose.heading_rad;
            let facing = o.plane.normal[1].atan2(o.plane.normal[0]) + turn;
            // The cue it followed last, long and dark, over the others.
            let mut cues: Vec<(usize, &Cue)> = o.reading.cues.iter().enumerate().collect();
            cues.sort_by_key(|&(k, _)| Some(k) == o.followed);
            for (k, cue) in cues {
                let (length_m, style) = if Some(k) == o.followed {
                    (5.0, FOLLOWED_RGB.stroke_width(3))
                } else {
                    (3.0, READ_RGB.mix(0.5).stroke_width(1))
                };
                for off in cue.dir.iter().filter_map(|d| d.navigation_offset_deg()) {
                    let b = facing + std::f64::consts::PI + off.to_radians();
                    let tip = (p.x_m + length_m * b.cos(), p.y_m + length_m * b.sin());
                    plot.draw(&PathElement::new(vec![(p.x_m, p.y_m), tip], style))
                        .map_err(err)?;
                }
            }
        }
        // Where it rode a lift or climbed stairs: a ring, labelled with where it went.
        let rides = rides_on(&changes, level);
        for ((x, y), _) in &rides {
            plot.draw(&Circle::new((*x, *y), 9, BLACK.stroke_width(2)))
                .map_err(err)?;
        }
        // Text last, placed so that no label covers another, the path, a mark, or leaves
        // the panel: the scale bar first, then the goal, what the robot read, the places.
        let mut placer = LabelPlacer::new(area);
        let px = |x: f64, y: f64| chart.backend_coord(&(x, y));
        let driven: Vec<(i32, i32)> = report
            .trajectory
            .iter()
            .filter(|p| p[2] as i64 == level)
            .map(|p| px(p[0], p[1]))
            .collect();
        placer.reserve_polyline(&driven, 3);
        for p in plan
            .places
            .iter()
            .filter(|p| plan.nodes[p.node].level == level)
        {
            let n = &plan.nodes[p.node];
            placer.reserve_marker(px(n.x_m, n.y_m), 5);
        }
        for s in plan.signs.iter().filter(|s| s.level == level) {
            placer.reserve_marker(px(s.x_m, s.y_m), 5);
        }
        for o in observations {
            if let Some(p) = o.true_pose.filter(|p| p.level == level) {
                placer.reserve_marker(px(p.x_m, p.y_m), 6);
            }
        }
        if let Some(first) = report.trajectory.first().filter(|p| p[2] as i64 == level) {
            placer.reserve_marker(px(first[0], first[1]), 8);
        }
        for ((x, y), _) in &rides {
            placer.reserve_marker(px(*x, *y), 11);
        }
        placer.reserve(draw_scale_bar(root, area, px_per_m)?);
        let mut labels: Vec<((f64, f64), String, RGBColor, f64)> = Vec::new();
        if let Some(g) = goal_place {
            let n = &plan.nodes[plan.places[g].node];
            if n.level == level {
                labels.push(((n.x_m, n.y_m), plan.places[g].name.clone(), GOAL_RGB, 14.0));
            }
        }
        for (at, text) in rides {
            labels.push((at, text, BLACK, 12.0));
        }
        let mut said: Vec<((f64, f64), String)> = Vec::new();
        for o in observations {
            let Some(p) = o.true_pose.filter(|p| p.level == level) else {
                continue;
            };
            let text = match o.followed.and_then(|k| o.reading.cues.get(k)) {
                Some(c) => format!(
                    "followed {}; {}",
                    reading_label(std::slice::from_ref(c)),
                    reading_label(&o.reading.cues)
                ),
                None => reading_label(&o.reading.cues),
            };
            // The same reading from about the same spot once.
            if said
                .iter()
                .any(|(at, t)| *t == text && (at.0 - p.x_m).hypot(at.1 - p.y_m) < 5.0)
            {
                continue;
            }
            said.push(((p.x_m, p.y_m), text.clone()));
            labels.push(((p.x_m, p.y_m), text, READ_RGB, 11.0));
        }
        for (i, p) in plan.places.iter().enumerate() {
            let n = &plan.nodes[p.node];
            if n.level == level && Some(i) != goal_place {
                labels.push(((n.x_m, n.y_m), p.name.clone(), PLACE_RGB, 11.0));
            }
        }
        for (at, text, colour, size) in labels {
            let anchor = chart.backend_coord(&at);
            if let Some(corner) = placer.place(anchor, &text, size) {
                root.draw(&Text::new(
                    text,
                    corner,
                    ("sans-serif", size).into_font().color(&colour),
                ))
                .map_err(err)?;
            }
        }
        if placer.left_out > 0 {
            tracing::debug!(
                "level {level}: {} labels left out for lack of room",
                placer.left_out
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::Direction;

    #[test]
    fn reading_labels_say_what_was_read() {
        let cues = vec![
            Cue::text("DAY XURGERY", Direction::Left),
            Cue::text("TOWER B", Direction::Right),
        ];
        assert_eq!(reading_label(&cues), "DAY XURGERY left; TOWER B right");
        assert_eq!(reading_label(&[]), "(nothing read)");
    }
}
