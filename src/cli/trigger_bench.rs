//! `signnav trigger-bench`: the sign trigger on a rendered 640x480 camera stream (a robot
//! walking up to boards of the hospital, and looking at bare walls), timed per frame, with
//! det+rec on every frame as the baseline. Frames are rendered before timing starts.

use super::Outcome;
use anyhow::Context;
use clap::Args;
use signnav::camera::CameraIntrinsics;
use signnav::onnx_runtime::models_dir;
use signnav::perception::ocr::OcrEngine;
use signnav::perception::trigger::SignTrigger;
use signnav::sim::camera_render::{CameraPose, SceneRenderer};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct TriggerBenchArgs {
    /// Frames in the stream (at 10 Hz, 1 m/s).
    #[arg(long, default_value_t = 200)]
    pub frames: usize,
    /// Floor plan; default: the embedded hospital.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Save the rendered frames as PNG files in DIR.
    #[arg(long)]
    pub frames_dir: Option<PathBuf>,
    /// Write the numbers as JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The trigger's recognition budget: the most recogniser strip (pixels wide at its
    /// 48-pixel height) read a frame, the tallest new lines first (0: no budget).
    #[arg(long, default_value_t = signnav::perception::trigger::MAX_STRIP_PX_PER_FRAME)]
    pub max_strip_px: u32,
}

pub fn run(args: TriggerBenchArgs, quiet: bool) -> anyhow::Result<Outcome> {
    super::require_ocr_models()?;
    signnav::limits::count(
        "--frames",
        args.frames,
        1,
        signnav::limits::MAX_TRIGGER_FRAMES,
    )
    .map_err(|e| super::BadInput(e.to_string()))?;
    super::run_files::RunFiles::new()
        .input("--map", args.map.as_deref())
        .output("--out", args.out.as_deref())
        .output_folder("--frames-dir", args.frames_dir.as_deref())
        .check()?;
    let plan = super::load_map(args.map.as_deref())?.plan;
    let k = CameraIntrinsics::default();
    let mut renderer = SceneRenderer::new();
    // Walk towards each board in turn from 10 m out along its normal, 0.1 m per frame,
    // with a little sway; every fourth approach looks away at the wall instead.
    let mut frames = Vec::with_capacity(args.frames);
    let mut board = 0usize;
    // Three passes over the frames (render, trigger, plain OCR), each with its bar.
    let bar = super::progress_bar(args.frames as u64, "frames rendered", quiet);
    while frames.len() < args.frames && !plan.signs.is_empty() {
        let sign = &plan.signs[board % plan.signs.len()];
        let f = sign.facing_deg.to_radians();
        let looking_away = board % 4 == 3;
        for step in 0..80 {
            if frames.len() >= args.frames {
                break;
            }
            let distance = 10.0 - 0.1 * step as f64;
            let sway = 0.3 * (step as f64 * 0.2).sin();
            let camera = CameraPose {
                x_m: sign.x_m + distance * f.cos() - sway * f.sin(),
                y_m: sign.y_m + distance * f.sin() + sway * f.cos(),
                level: sign.level,
                heading_rad: if looking_away {
                    f
                } else {
                    f + std::f64::consts::PI
                },
                height_m: 1.2,
            };
            frames.push(renderer.render(&plan, &k, &camera, &[]).rgb);
            bar.inc(1);
        }
        board += 1;
    }
    if let Some(out) = &args.frames_dir {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        for (i, frame) in frames.iter().enumerate() {
            let path = out.join(format!("frame_{i:05}.png"));
            frame
                .save(&path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let dir = models_dir();
    let places = plan.place_names();
    let mut trigger = SignTrigger::new(
        OcrEngine::load(&dir).context("loading the OCR models")?,
        places,
    );
    trigger.settings.max_strip_px_per_frame = (args.max_strip_px > 0).then_some(args.max_strip_px);
    // Warm-up: the first runs allocate.
    for frame in frames.iter().take(3) {
        trigger.decide(frame)?;
    }
    trigger.reset();
    let mut latencies = Vec::with_capacity(frames.len());
    let (mut det_ms, mut rec_ms) = (Vec::new(), Vec::new());
    let (mut fired, mut recognized, mut reused, mut deferred) = (0, 0, 0, 0);
    bar.finish_and_clear();
    let bar = super::progress_bar(frames.len() as u64, "frames through the trigger", quiet);
    let wall = Instant::now();
    for frame in &frames {
        bar.inc(1);
        let d = trigger.decide(frame)?;
        latencies.push(d.total_ms);
        det_ms.push(d.det_ms);
        rec_ms.push(d.rec_ms);
        fired += usize::from(d.fire);
        recognized += d.recognized_regions;
        reused += d.reused_regions;
        deferred += d.deferred_regions;
    }
    let trigger_s = wall.elapsed().as_secs_f64();
    let mut ocr = OcrEngine::load(&dir)?;
    let mut baseline = Vec::with_capacity(frames.len());
    bar.finish_and_clear();
    let bar = super::progress_bar(frames.len() as u64, "frames through plain OCR", quiet);
    let wall = Instant::now();
    for frame in &frames {
        bar.inc(1);
        let started = Instant::now();
        ocr.read(frame)?;
        baseline.push(started.elapsed().as_secs_f64() * 1e3);
    }
    let baseline_s = wall.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let summary = serde_json::json!({
        "frames": frames.len(),
        "width": k.width_px,
        "height": k.height_px,
        "trigger": {
            "fps": frames.len() as f64 / trigger_s,
            "latency_ms": percentiles(&mut latencies),
            "detection_ms": percentiles(&mut det_ms),
            "recognition_ms": percentiles(&mut rec_ms),
            "fired": fired,
            "regions_recognized": recognized,
            "regions_reused": reused,
            "regions_deferred": deferred,
            "max_strip_px_per_frame": args.max_strip_px,
        },
        "det_rec_every_frame": {
            "fps": frames.len() as f64 / baseline_s,
            "latency_ms": percentiles(&mut baseline),
        },
        "peak_rss_mib": peak_rss_mib(),
    });
    if !quiet {
        let t = &summary["trigger"];
        let b = &summary["det_rec_every_frame"];
        eprintln!(
            "trigger: {:.1} fps, latency p50 {:.1} / p90 {:.1} / p99 {:.1} ms; fired on {fired} of {} frames; {recognized} regions recognised, {reused} re-used, {deferred} left for a later frame",
            t["fps"].as_f64().unwrap_or(0.0),
            t["latency_ms"]["p50"].as_f64().unwrap_or(0.0),
            t["latency_ms"]["p90"].as_f64().unwrap_or(0.0),
            t["latency_ms"]["p99"].as_f64().unwrap_or(0.0),
            frames.len()
        );
        eprintln!(
            "det+rec every frame: {:.1} fps, p50 {:.1} ms; peak RSS {:.0} MiB",
            b["fps"].as_f64().unwrap_or(0.0),
            b["latency_ms"]["p50"].as_f64().unwrap_or(0.0),
            summary["peak_rss_mib"].as_f64().unwrap_or(0.0)
        );
    }
    if let Some(path) = &args.out {
        super::write_output(path, &serde_json::to_string_pretty(&summary)?)?;
    }
    Ok(Outcome::Success)
}

fn percentiles(values: &mut [f64]) -> serde_json::Value {
    values.sort_by(f64::total_cmp);
    let at = |q: f64| signnav::stats::percentile(values, q);
    serde_json::json!({"p50": at(0.5), "p90": at(0.9), "p99": at(0.99), "max": values.last()})
}

/// Peak resident memory of this process (Linux `VmHWM`), in MiB.
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
