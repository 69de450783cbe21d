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
use layout::{draw_legend, draw_scale_bar, route_bounds, route_levels, LabelPlacer, LegendMark};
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

fn picture_size(plan: &FloorPlan, levels: usize) -> (u32, u32) {
    let (x0, x1, y0, y1) = route_bounds(plan);
    let panel_w = 900.0;
    let panel_h = (panel_w * (y1 - y0) / (x1 - x0).max(1e-6)).clamp(300.0, 1400.0);
    ((panel_w as u32) * levels.max(1) as u32, panel_h as u32 + 60)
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
    let panels = root.split_evenly((1, levels.len().max(1)));
    let (x0, x1, y0, y1) = route_bounds(plan);
    let goal_place = plan.find_place(&report.goal).map(|(p, _)| p);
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
    for (index, (panel, &level)) in panels.iter().zip(levels).enumerate() {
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
            for cue in &o.reading.cues {
                for off in cue.dir.iter().filter_map(|d| d.navigation_offset_deg()) {
                    let b = facing + std::f64::consts::PI + off.to_radians();
                    let tip = (p.x_m + 3.0 * b.cos(), p.y_m + 3.0 * b.sin());
                    plot.draw(&PathElement::new(
                        vec![(p.x_m, p.y_m), tip],
                        READ_RGB.mix(0.5).stroke_width(1),
                    ))
                    .map_err(err)?;
                }
            }
        }
        // Text last, placed so that no label covers another or leaves the panel: the
        // legend and scale bar first, then the goal, what the robot read, the places.
        let mut placer = LabelPlacer::new(area);
        if index == 0 {
            placer.reserve(draw_legend(
                root,
                area,
                &[
                    (LegendMark::Triangle(BLACK), "start"),
                    (LegendMark::Dot(GOAL_RGB, 6), "goal"),
                    (LegendMark::Dot(PLACE_RGB, 4), "place"),
                    (LegendMark::Square(READ_RGB), "sign read"),
                    (LegendMark::Square(UNREAD_RGB), "sign not read"),
                    (LegendMark::Cross(READ_RGB), "read from here: what it read"),
                    (LegendMark::Line(PATH_RGB), "path driven"),
                ],
            )?);
        }
        placer.reserve(draw_scale_bar(root, area, px_per_m)?);
        let mut labels: Vec<((f64, f64), String, RGBColor, f64)> = Vec::new();
        if let Some(g) = goal_place {
            let n = &plan.nodes[plan.places[g].node];
            if n.level == level {
                labels.push(((n.x_m, n.y_m), plan.places[g].name.clone(), GOAL_RGB, 14.0));
            }
        }
        let mut said: Vec<((f64, f64), String)> = Vec::new();
        for o in observations {
            let Some(p) = o.true_pose.filter(|p| p.level == level) else {
                continue;
            };
            let text = reading_label(&o.reading.cues);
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
