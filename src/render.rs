//! Pictures of missions: the floor plan (one panel per level), its signs, the robot's
//! trajectory and where each sign was read. SVG has labels; PNG draws the same shapes
//! without text (plotters' bitmap text needs system fonts, which we do not assume).

use crate::floorplan::FloorPlan;
use crate::mission::report::MissionReport;
use crate::mission::SignObservation;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("unsupported picture format {0:?} (use .svg or .png)")]
    Format(String),
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// Renders a mission to `.svg` or `.png`.
pub fn render_mission(
    plan: &FloorPlan,
    report: &MissionReport,
    observations: &[SignObservation],
    path: &Path,
) -> Result<(), RenderError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mut levels: Vec<i64> = plan.nodes.iter().map(|n| n.level).collect();
    levels.sort_unstable();
    levels.dedup();
    let (w, h) = picture_size(plan, levels.len());
    match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(path, (w, h)).into_drawing_area();
            draw(&root, plan, report, observations, &levels, true)
        }
        "png" => {
            let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
            draw(&root, plan, report, observations, &levels, false)
        }
        other => Err(RenderError::Format(other.to_string())),
    }
}

fn bounds(plan: &FloorPlan) -> (f64, f64, f64, f64) {
    let xs = plan
        .nodes
        .iter()
        .map(|n| n.x_m)
        .chain(plan.signs.iter().map(|s| s.x_m));
    let ys = plan
        .nodes
        .iter()
        .map(|n| n.y_m)
        .chain(plan.signs.iter().map(|s| s.y_m));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let pad = ((x1 - x0).max(y1 - y0) * 0.06).max(2.0);
    (x0 - pad, x1 + pad, y0 - pad, y1 + pad)
}

fn picture_size(plan: &FloorPlan, levels: usize) -> (u32, u32) {
    let (x0, x1, y0, y1) = bounds(plan);
    let panel_w = 900.0;
    let panel_h = (panel_w * (y1 - y0) / (x1 - x0).max(1e-6)).clamp(300.0, 1400.0);
    ((panel_w as u32) * levels.max(1) as u32, panel_h as u32 + 60)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &FloorPlan,
    report: &MissionReport,
    observations: &[SignObservation],
    levels: &[i64],
    labels: bool,
) -> Result<(), RenderError> {
    let err = |e: String| RenderError::Draw(e);
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((1, levels.len().max(1)));
    let (x0, x1, y0, y1) = bounds(plan);
    let goal_place = plan.find_place(&report.goal).map(|(p, _)| p);
    for (panel, &level) in panels.iter().zip(levels) {
        let mut builder = ChartBuilder::on(panel);
        builder.margin(10);
        if labels {
            let title = format!(
                "{} level {} | goal {:?}: {} ({}), SPL {:.2}",
                plan.name,
                level,
                report.goal,
                if report.success { "success" } else { "failure" },
                report.stop_reason,
                report.spl
            );
            builder.caption(title, ("sans-serif", 16));
        }
        let chart = builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(e.to_string()))?;
        let plot = chart.plotting_area();
        for wall in plan.walls.iter().filter(|w| w.level == level) {
            let pts: Vec<(f64, f64)> = wall.points.iter().map(|p| (p[0], p[1])).collect();
            plot.draw(&PathElement::new(pts, BLACK.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
        }
        for e in plan.edges.iter().filter(|e| e.walkable) {
            let (Some(a), Some(b)) = (plan.node_index(e.start_id), plan.node_index(e.end_id))
            else {
                continue;
            };
            if plan.nodes[a].level != level && plan.nodes[b].level != level {
                continue;
            }
            let pts: Vec<(f64, f64)> = e.points.iter().map(|p| (p[0], p[1])).collect();
            plot.draw(&PathElement::new(
                pts,
                RGBColor(190, 190, 190).stroke_width(3),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        for (i, p) in plan.places.iter().enumerate() {
            let n = &plan.nodes[p.node];
            if n.level != level {
                continue;
            }
            let colour = if Some(i) == goal_place {
                RGBColor(200, 0, 160)
            } else {
                BLUE
            };
            plot.draw(&Circle::new(
                (n.x_m, n.y_m),
                if Some(i) == goal_place { 8 } else { 5 },
                colour.filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
            if labels {
                plot.draw(&Text::new(
                    p.name.clone(),
                    (n.x_m, n.y_m),
                    ("sans-serif", 12).into_font().color(&colour),
                ))
                .map_err(|e| err(e.to_string()))?;
            }
        }
        // Observations carry tracker ids, not sign ids: a board counts as read when it
        // faces a viewpoint the robot truly read from, within 8 m.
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
        for s in plan.signs.iter().filter(|s| s.level == level) {
            let colour = if read.contains(&s.id) {
                RGBColor(0, 150, 0)
            } else {
                RGBColor(240, 140, 0)
            };
            let f = s.facing_deg.to_radians();
            let tip = (s.x_m + 2.0 * f.cos(), s.y_m + 2.0 * f.sin());
            plot.draw(&PathElement::new(
                vec![(s.x_m, s.y_m), tip],
                colour.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
            plot.draw(&Rectangle::new(
                [(s.x_m - 0.7, s.y_m - 0.7), (s.x_m + 0.7, s.y_m + 0.7)],
                colour.filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
            if labels && read.contains(&s.id) {
                let text: Vec<String> = s
                    .cues
                    .iter()
                    .take(3)
                    .map(|c| {
                        format!(
                            "{} {}",
                            c.place,
                            serde_json::to_string(&c.dir)
                                .unwrap_or_default()
                                .trim_matches('"')
                        )
                    })
                    .collect();
                plot.draw(&Text::new(
                    text.join("; "),
                    (s.x_m, s.y_m - 2.5),
                    ("sans-serif", 9).into_font().color(&colour),
                ))
                .map_err(|e| err(e.to_string()))?;
            }
        }
        let path: Vec<(f64, f64)> = report
            .trajectory
            .iter()
            .filter(|p| p[2] as i64 == level)
            .map(|p| (p[0], p[1]))
            .collect();
        if path.len() >= 2 {
            plot.draw(&PathElement::new(path.clone(), RED.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
        }
        if let Some(first) = report.trajectory.first().filter(|p| p[2] as i64 == level) {
            plot.draw(&TriangleMarker::new(
                (first[0], first[1]),
                9,
                BLACK.filled(),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        // Where each sign was read, with its cues as arrows (map frame, from ground truth).
        for o in observations {
            let Some(p) = o.true_pose.filter(|p| p.level == level) else {
                continue;
            };
            plot.draw(&Cross::new(
                (p.x_m, p.y_m),
                6,
                RGBColor(0, 150, 0).stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
            let turn = p.heading_rad - o.pose.heading_rad;
            let facing = o.plane.normal[1].atan2(o.plane.normal[0]) + turn;
            for cue in &o.reading.cues {
                for off in cue.dir.iter().filter_map(|d| d.navigation_offset_deg()) {
                    let b = facing + std::f64::consts::PI + off.to_radians();
                    let tip = (p.x_m + 3.0 * b.cos(), p.y_m + 3.0 * b.sin());
                    plot.draw(&PathElement::new(
                        vec![(p.x_m, p.y_m), tip],
                        RGBColor(0, 150, 0).mix(0.5).stroke_width(1),
                    ))
                    .map_err(|e| err(e.to_string()))?;
                }
            }
        }
    }
    root.present().map_err(|e| err(e.to_string()))
}
