//! `bench --plot`: success rate and mean SPL per map, one bar per strategy (and sensor
//! model, when several were run), the legend in a row under the panels, off the bars.

use super::{with_canvas, RenderError};
use crate::bench::BenchSummary;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// How one panel reads its value from a summary.
type Metric = fn(&BenchSummary) -> f64;

/// Draws the bench summaries to `.svg` or `.png`.
pub fn plot_bench(summaries: &[BenchSummary], path: &Path) -> Result<(), RenderError> {
    let mut maps: Vec<String> = Vec::new();
    for s in summaries {
        if !maps.contains(&s.map) {
            maps.push(s.map.clone());
        }
    }
    let width = (300 + 140 * maps.len() as u32).clamp(700, 2400);
    with_canvas(
        path,
        (width, 520),
        |root| draw(root, summaries, &maps),
        |root| draw(root, summaries, &maps),
    )
}

/// The bar a summary belongs to: its strategy, and its sensors when several were run.
fn series_name(s: &BenchSummary, several_sensors: bool) -> String {
    if several_sensors {
        format!("{} ({} sensors)", s.strategy, s.sensors)
    } else {
        s.strategy.clone()
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    summaries: &[BenchSummary],
    maps: &[String],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let mut sensors: Vec<&str> = summaries.iter().map(|s| s.sensors.as_str()).collect();
    sensors.sort_unstable();
    sensors.dedup();
    let several_sensors = sensors.len() > 1;
    let mut series: Vec<String> = Vec::new();
    for s in summaries {
        let name = series_name(s, several_sensors);
        if !series.contains(&name) {
            series.push(name);
        }
    }
    let (charts, legend) = root.split_vertically(root.dim_in_pixel().1.saturating_sub(50));
    let panels = charts.split_evenly((1, 2));
    let metrics: [(&str, Metric); 2] = [
        ("success rate", |s| s.success_rate),
        ("mean SPL", |s| s.mean_spl),
    ];
    let groups = maps.len().max(1) as f64;
    let bar_width = 0.8 / series.len().max(1) as f64;
    for (panel, (metric, value)) in panels.iter().zip(metrics) {
        let mut chart = ChartBuilder::on(panel)
            .margin(15)
            .caption(format!("{metric} per map"), ("sans-serif", 18))
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..groups, 0.0..1.05)
            .map_err(err)?;
        let names = maps.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(maps.len() * 2 + 1)
            .x_label_formatter(&|x: &f64| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.26 {
                    names.get(i).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(metric)
            .draw()
            .map_err(err)?;
        for (si, name) in series.iter().enumerate() {
            let colour = COLOURS[si % COLOURS.len()];
            let bars: Vec<Rectangle<(f64, f64)>> = summaries
                .iter()
                .filter(|s| &series_name(s, several_sensors) == name)
                .filter_map(|s| {
                    let mi = maps.iter().position(|m| m == &s.map)? as f64;
                    let x0 = mi + 0.1 + si as f64 * bar_width;
                    Some(Rectangle::new(
                        [(x0, 0.0), (x0 + bar_width * 0.9, value(s).clamp(0.0, 1.0))],
                        colour.filled(),
                    ))
                })
                .collect();
            chart.draw_series(bars).map_err(err)?;
        }
    }
    // The legend in a row of its own, under both panels.
    let mut x = 60;
    for (si, name) in series.iter().enumerate() {
        let colour = COLOURS[si % COLOURS.len()];
        legend
            .draw(&Rectangle::new([(x, 18), (x + 14, 32)], colour.filled()))
            .map_err(err)?;
        legend
            .draw(&Text::new(
                name.clone(),
                (x + 20, 17),
                ("sans-serif", 14).into_font(),
            ))
            .map_err(err)?;
        x += 40 + super::layout::text_box_px(name, 14.0).0;
    }
    Ok(())
}
