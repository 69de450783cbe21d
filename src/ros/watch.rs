//! `signnav ros watch`: subscribes to a camera stream, counts what arrives (gaps show as
//! lost frames), measures stamp-to-arrival latency, and optionally runs the sign trigger
//! on every frame, publishing each decision as JSON on `std_msgs/String` and measuring
//! frame-to-decision latency. Every wait is bounded by the timeout.

use super::msgs::*;
use super::{node, topic, RosError, RosOptions};
use crate::perception::trigger::SignTrigger;
use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct WatchSettings {
    pub image_topic: String,
    pub decision_topic: String,
    /// Stop after this many frames, or when no frame came for `idle_timeout`, or at `timeout`.
    pub frames: u64,
    pub timeout: Duration,
    pub idle_timeout: Duration,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct WatchSummary {
    pub frames_received: u64,
    pub bytes_received: u64,
    pub encodings: Vec<String>,
    pub first_to_last_s: f64,
    pub rate_hz: f64,
    pub latency_ms_median: Option<f64>,
    pub latency_ms_p95: Option<f64>,
    pub trigger_decisions: u64,
    pub trigger_fired: u64,
    pub frame_to_decision_ms_median: Option<f64>,
    pub frame_to_decision_ms_p95: Option<f64>,
    /// User + system CPU seconds of this process, and per second of stream received.
    pub cpu_s: Option<f64>,
    pub cpu_per_stream_s: Option<f64>,
}

pub fn run(
    options: &RosOptions,
    settings: &WatchSettings,
    mut trigger: Option<SignTrigger>,
) -> Result<WatchSummary, RosError> {
    let context = options.context()?;
    let mut node = node(&context, "watch")?;
    let qos = options.sensor_qos();
    let dds = |e: ros2_client::CreateError| RosError::Dds(e.to_string());
    let images = node
        .create_subscription::<Image>(
            &topic(&node, &settings.image_topic, "sensor_msgs", "Image", &qos)?,
            None,
        )
        .map_err(dds)?;
    let decisions = node
        .create_publisher::<String>(
            &topic(
                &node,
                &settings.decision_topic,
                "std_msgs",
                "String",
                &ros2_client::QosProfile::publisher_default(),
            )?,
            None,
        )
        .map_err(dds)?;
    let started = Instant::now();
    let mut last_frame = Instant::now();
    let mut first: Option<Instant> = None;
    let mut summary = WatchSummary::default();
    let (mut latencies, mut decision_ms) = (Vec::new(), Vec::new());
    while summary.frames_received < settings.frames
        && started.elapsed() < settings.timeout
        && (first.is_none() || last_frame.elapsed() < settings.idle_timeout)
    {
        match images.take() {
            Ok(Some((image, _))) => {
                let arrived = Instant::now();
                let now = super::msgs::wall_stamp().as_secs_f64();
                latencies.push((now - image.header.stamp.as_secs_f64()) * 1e3);
                first.get_or_insert(arrived);
                last_frame = arrived;
                summary.frames_received += 1;
                summary.bytes_received += image.data.len() as u64;
                if !summary.encodings.contains(&image.encoding) {
                    summary.encodings.push(image.encoding.clone());
                }
                if let Some(trigger) = trigger.as_mut() {
                    if let Some(rgb) = to_rgb(&image) {
                        if let Ok(d) = trigger.decide(&rgb) {
                            summary.trigger_decisions += 1;
                            summary.trigger_fired += u64::from(d.fire);
                            let json = serde_json::json!({
                                "stamp": image.header.stamp.as_secs_f64(),
                                "fire": d.fire,
                                "reason": d.reason,
                                "places_seen": d.places_seen,
                            });
                            let _ = decisions.publish(json.to_string());
                            decision_ms.push(
                                arrived.elapsed().as_secs_f64() * 1e3
                                    + latencies.last().copied().unwrap_or(0.0),
                            );
                        }
                    }
                }
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(1)),
            Err(e) => return Err(RosError::Dds(format!("reading images: {e:?}"))),
        }
    }
    if let (Some(first), true) = (first, summary.frames_received > 1) {
        summary.first_to_last_s = (last_frame - first).as_secs_f64();
        summary.rate_hz = (summary.frames_received - 1) as f64 / summary.first_to_last_s.max(1e-9);
    }
    let median = |v: &mut Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        crate::stats::percentile(v, q)
    };
    summary.latency_ms_median = median(&mut latencies, 0.5);
    summary.latency_ms_p95 = median(&mut latencies, 0.95);
    summary.frame_to_decision_ms_median = median(&mut decision_ms, 0.5);
    summary.frame_to_decision_ms_p95 = median(&mut decision_ms, 0.95);
    summary.cpu_s = process_cpu_s();
    if summary.first_to_last_s > 0.0 {
        summary.cpu_per_stream_s = summary.cpu_s.map(|c| c / summary.first_to_last_s);
    }
    Ok(summary)
}

/// An rgb8/bgr8 (or mono8) image as RGB.
pub fn to_rgb(image: &Image) -> Option<image::RgbImage> {
    let (w, h) = (image.width, image.height);
    let step = image.step as usize;
    let mut out = image::RgbImage::new(w, h);
    for y in 0..h as usize {
        let row = image.data.get(y * step..y * step + step)?;
        for x in 0..w as usize {
            let p = match image.encoding.as_str() {
                "rgb8" => [*row.get(3 * x)?, *row.get(3 * x + 1)?, *row.get(3 * x + 2)?],
                "bgr8" => [*row.get(3 * x + 2)?, *row.get(3 * x + 1)?, *row.get(3 * x)?],
                "mono8" => [*row.get(x)?; 3],
                _ => return None,
            };
            out.put_pixel(x as u32, y as u32, image::Rgb(p));
        }
    }
    Some(out)
}

/// User + system CPU seconds of this process so far.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
