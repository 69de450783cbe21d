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

/// `bench --generated N --plot`: success and SPL by building size (top row) and by sign
/// density (bottom row), one bar per strategy.
pub fn plot_generated(summaries: &[BenchSummary], path: &Path) -> Result<(), RenderError> {
    let present = |labels: &[&str]| -> Vec<String> {
        labels
            .iter()
            .filter(|l| summaries.iter().any(|s| s.map == **l))
            .map(|l| l.to_string())
            .collect()
    };
    let sizes = present(&["gen 10-40 j", "gen 41-300 j", "gen 301-2000 j"]);
    let densities = present(&[
        "gen boards 1/3",
        "gen boards 1/2",
        "gen boards 3/4",
        "gen boards all",
    ]);
    with_canvas(
        path,
        (1000, 900),
        |root| draw_generated(root, summaries, &sizes, &densities),
        |root| draw_generated(root, summaries, &sizes, &densities),
    )
}

fn draw_generated<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    summaries: &[BenchSummary],
    sizes: &[String],
    densities: &[String],
) -> Result<(), String> {
    let (charts, legend) = start(root)?;
    let (top, bottom) = charts.split_vertically(charts.dim_in_pixel().1 / 2);
    draw_panels(&top, summaries, sizes, "by building size")?;
    draw_panels(&bottom, summaries, densities, "by sign density")?;
    draw_legend(&legend, summaries)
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
    let (charts, legend) = start(root)?;
    draw_panels(&charts, summaries, maps, "per map")?;
    draw_legend(&legend, summaries)
}

/// Clears the canvas and splits it into the charts and a legend row under them.
type ChartsAndLegend<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

fn start<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>) -> Result<ChartsAndLegend<DB>, String> {
    root.fill(&WHITE)
        .map_err(|e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string())?;
    Ok(root.split_vertically(root.dim_in_pixel().1.saturating_sub(50)))
}

/// The series (bars) of the summaries: strategies, and sensors when several were run.
fn series_of(summaries: &[BenchSummary]) -> (Vec<String>, bool) {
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
    (series, several_sensors)
}

/// Two panels side by side (success rate, mean SPL), a group of bars per label of
/// `groups` (the summaries' `map`), a bar per series.
fn draw_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    summaries: &[BenchSummary],
    maps: &[String],
    title: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (series, several_sensors) = series_of(summaries);
    let panels = area.split_evenly((1, 2));
    let metrics: [(&str, Metric); 2] = [
        ("success rate", |s| s.success_rate),
        ("mean SPL", |s| s.mean_spl),
    ];
    let groups = maps.len().max(1) as f64;
    let bar_width = 0.8 / series.len().max(1) as f64;
    for (panel, (metric, value)) in panels.iter().zip(metrics) {
        let mut chart = ChartBuilder::on(panel)
            .margin(15)
            .caption(format!("{metric} {title}"), ("sans-serif", 18))
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..groups, 0.0..1.05)
            .map_err(err)?;
        let names: Vec<String> = maps
            .iter()
            .map(|m| m.strip_prefix("gen ").unwrap_or(m).to_string())
            .collect();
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
    Ok(())
}

/// The legend in a row of its own, under the panels.
fn draw_legend<DB: DrawingBackend>(
    legend: &DrawingArea<DB, Shift>,
    summaries: &[BenchSummary],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (series, _) = series_of(summaries);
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
