//! The sensor streams: camera, depth, camera info, odometry and laser scans, drained
//! into bounded buffers each time the world is asked anything.

use super::RosWorld;
use crate::camera::CameraIntrinsics;
use crate::geometry::{Pose, Pose2, Transform};
use crate::perception::plane::DepthImage;
use crate::ros::msgs::{Image, LaserScan};
use std::time::{Duration, Instant};

/// Laser scans with more rays than this are refused (a driver's full circle at a tenth
/// of a degree is 3,600 rays).
pub(super) const MAX_SCAN_RAYS: usize = 100_000;
/// How long a junction waits for a laser scan taken there.
pub(super) const SCAN_WAIT: Duration = Duration::from_secs(2);
/// Depth frames and odometry messages kept to match camera stamps.
const DEPTH_FRAMES_KEPT: usize = 8;
const ODOMETRY_KEPT: usize = 64;
/// An odometry jump longer than this, after this long without odometry or to near the
/// origin, is a driver that restarted (its odometry begins again at zero).
const ODOMETRY_RESET_M: f64 = 2.0;
const ODOMETRY_RESET_SILENCE: Duration = Duration::from_secs(1);
/// An odometry jump longer than this between two messages is not counted as driven.
const ODOMETER_MAX_STEP_M: f64 = 2.0;

impl RosWorld {
    pub(super) fn drain_inputs(&mut self) {
        loop {
            match self.images.take() {
                Ok(Some((image, _))) => {
                    self.stats.frames_received += 1;
                    if let Some(sink) = self.sensor_sink.as_mut() {
                        sink(super::RobotSensor::Image(&image));
                    }
                    self.latest_image = Some(image);
                    self.last_frame_at = Some(Instant::now());
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("camera: {e:?}");
                    break;
                }
            }
        }
        while let Ok(Some((depth, _))) = self.depths.take() {
            self.stats.depth_frames_received += 1;
            if let Some(sink) = self.sensor_sink.as_mut() {
                sink(super::RobotSensor::Depth(&depth));
            }
            self.depth_frames.push_back(depth);
            if self.depth_frames.len() > DEPTH_FRAMES_KEPT {
                self.depth_frames.pop_front();
            }
        }
        while let Ok(Some((info, _))) = self.infos.take() {
            if info.k[0] > 0.0 && info.k[4] > 0.0 && info.width > 0 && info.height > 0 {
                self.intrinsics = CameraIntrinsics {
                    width_px: info.width,
                    height_px: info.height,
                    fx_px: info.k[0],
                    fy_px: info.k[4],
                    cx_px: info.k[2],
                    cy_px: info.k[5],
                };
                self.intrinsics_from_info = true;
            }
        }
        while let Ok(Some((scan, _))) = self.scans_in.take() {
            if scan.ranges.len() > MAX_SCAN_RAYS || !scan.angle_increment.is_finite() {
                tracing::warn!(
                    "laser scan with {} rays and increment {} skipped",
                    scan.ranges.len(),
                    scan.angle_increment
                );
                continue;
            }
            self.stats.scans_received += 1;
            if let Some(sink) = self.sensor_sink.as_mut() {
                sink(super::RobotSensor::Scan(&scan));
            }
            self.latest_scan = Some(scan);
        }
        while let Ok(Some((text, _))) = self.level_state_in.take() {
            match crate::ros::levels::parse_state(&text) {
                Ok(state) => {
                    self.stats.level_states += 1;
                    self.level_state = Some((state, Instant::now()));
                }
                Err(e) => tracing::warn!("level state skipped: {e}"),
            }
        }
        while let Ok(Some((odom, _))) = self.odometry_in.take() {
            let p = &odom.pose.pose;
            let raw = [p.position.x, p.position.y, p.orientation.yaw_rad()];
            if !raw.iter().all(|v| v.is_finite()) {
                continue;
            }
            let now = Instant::now();
            if let (Some((last_raw, heard)), Some(last)) = (self.last_odometry_raw, self.odometry) {
                let jump_m = (raw[0] - last_raw[0]).hypot(raw[1] - last_raw[1]);
                let silent = now.duration_since(heard) >= ODOMETRY_RESET_SILENCE;
                // A restarted odometry begins near its origin with its heading near zero,
                // however far (or little) the robot had come: after a silence, a jump to
                // there in place or in heading is a restart, not motion.
                let turn_deg = crate::geometry::wrap_rad(raw[2] - last_raw[2])
                    .abs()
                    .to_degrees();
                let near_origin = raw[0].hypot(raw[1]) < 0.5 && raw[2].abs() < 0.2;
                let far_jump = jump_m > ODOMETRY_RESET_M && (silent || near_origin);
                let restart = silent && near_origin && (jump_m > 0.3 || turn_deg > 10.0);
                if far_jump || restart {
                    // The driver restarted and its odometry began again at zero: the
                    // robot stands where it last was, so the frame is re-anchored there
                    // and everything kept in it (junctions, boards, plates) stays true.
                    self.odometry_correction =
                        Transform::placing(Pose::of(&last), Pose::new(raw[0], raw[1], raw[2]));
                    self.stats.odometry_resets += 1;
                    tracing::warn!(
                        "the odometry jumped {jump_m:.1} m after {:.1} s of silence: taken for \
                         a restarted driver, re-anchored where the robot last was",
                        now.duration_since(heard).as_secs_f64()
                    );
                }
            }
            self.last_odometry_raw = Some((raw, now));
            let pose = (self.odometry_correction * Pose::new(raw[0], raw[1], raw[2])).on_level(0);
            self.stats.odometry_received += 1;
            if let Some(last) = self.odometry {
                let step = last.distance_to(pose.x_m, pose.y_m);
                if step <= ODOMETER_MAX_STEP_M {
                    self.stats.odometer_m += step;
                }
            }
            self.odometry_history
                .push_back((odom.header.stamp.as_secs_f64(), pose));
            if self.odometry_history.len() > ODOMETRY_KEPT {
                self.odometry_history.pop_front();
            }
            self.odometry = Some(pose);
            if let Some(sink) = self.sensor_sink.as_mut() {
                sink(super::RobotSensor::Odometry(pose));
            }
        }
    }

    /// The odometry pose nearest `stamp_s` (within 0.15 s), else the latest.
    pub(super) fn odometry_at(&self, stamp_s: f64) -> Option<Pose2> {
        self.odometry_history
            .iter()
            .min_by(|a, b| (a.0 - stamp_s).abs().total_cmp(&(b.0 - stamp_s).abs()))
            .filter(|(t, _)| (t - stamp_s).abs() <= 0.15)
            .map(|(_, p)| *p)
            .or(self.odometry)
    }

    pub(super) fn depth_at(&self, stamp_s: f64) -> Option<DepthImage> {
        let depth = self
            .depth_frames
            .iter()
            .min_by(|a, b| {
                (a.header.stamp.as_secs_f64() - stamp_s)
                    .abs()
                    .total_cmp(&(b.header.stamp.as_secs_f64() - stamp_s).abs())
            })
            .filter(|d| (d.header.stamp.as_secs_f64() - stamp_s).abs() <= 0.06)?;
        depth_image(depth)
    }

    /// The newest scan stamped at or after `since_s`, with the odometry pose it was
    /// taken at; with `wait`, waits up to [`SCAN_WAIT`] for one (at once on a robot that
    /// never sent a scan).
    pub(super) fn scan_since(&mut self, since_s: f64, wait: bool) -> Option<(LaserScan, Pose2)> {
        let waiting = Instant::now();
        loop {
            self.drain_inputs();
            let fresh = self
                .latest_scan
                .as_ref()
                .filter(|scan| scan.header.stamp.as_secs_f64() >= since_s);
            if let Some(scan) = fresh {
                let pose = self.odometry_at(scan.header.stamp.as_secs_f64())?;
                return Some((scan.clone(), pose));
            }
            if !wait || self.stats.scans_received == 0 || waiting.elapsed() > SCAN_WAIT {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// A `sensor_msgs/LaserScan` as the scan readers take it.
pub(super) fn scan_view(scan: &LaserScan) -> crate::perception::scan::Scan<'_> {
    crate::perception::scan::Scan {
        angle_min_rad: f64::from(scan.angle_min),
        angle_increment_rad: f64::from(scan.angle_increment),
        range_min_m: f64::from(scan.range_min),
        range_max_m: f64::from(scan.range_max),
        ranges_m: &scan.ranges,
    }
}

/// A depth image message (16UC1 millimetres or 32FC1 metres) as a [`DepthImage`].
pub fn depth_image(image: &Image) -> Option<DepthImage> {
    let (w, h) = (image.width as usize, image.height as usize);
    let step = image.step as usize;
    let big = image.is_bigendian != 0;
    match image.encoding.as_str() {
        "32FC1" => {
            let mut data = Vec::with_capacity(w * h);
            for y in 0..h {
                let row = image.data.get(y * step..y * step + w * 4)?;
                data.extend(row.chunks_exact(4).map(|b| {
                    let b = [b[0], b[1], b[2], b[3]];
                    if big {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    }
                }));
            }
            Some(DepthImage::Metres {
                width: image.width,
                height: image.height,
                data,
            })
        }
        "16UC1" | "mono16" => {
            let mut data = Vec::with_capacity(w * h);
            for y in 0..h {
                let row = image.data.get(y * step..y * step + w * 2)?;
                data.extend(row.chunks_exact(2).map(|b| {
                    if big {
                        u16::from_be_bytes([b[0], b[1]])
                    } else {
                        u16::from_le_bytes([b[0], b[1]])
                    }
                }));
            }
            Some(DepthImage::Millimetres {
                width: image.width,
                height: image.height,
                data,
            })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msgs::Header;

    #[test]
    fn depth_messages_decode_in_both_encodings_and_bad_ones_are_refused() {
        let header = Header::default();
        let metres = Image {
            header: header.clone(),
            height: 1,
            width: 2,
            encoding: "32FC1".into(),
            is_bigendian: 0,
            step: 8,
            data: [1.5f32.to_le_bytes(), 0.0f32.to_le_bytes()].concat(),
        };
        let d = depth_image(&metres).unwrap();
        assert_eq!(d.depth_m(0, 0), Some(1.5));
        assert_eq!(d.depth_m(1, 0), None, "0 is no reading");
        let mm = Image {
            header: header.clone(),
            height: 1,
            width: 1,
            encoding: "16UC1".into(),
            is_bigendian: 1,
            step: 2,
            data: 2500u16.to_be_bytes().to_vec(),
        };
        assert_eq!(depth_image(&mm).unwrap().depth_m(0, 0), Some(2.5));
        let short = Image {
            data: vec![0; 3],
            ..metres.clone()
        };
        assert!(depth_image(&short).is_none(), "truncated data");
        let other = Image {
            encoding: "rgb8".into(),
            ..metres
        };
        assert!(depth_image(&other).is_none());
    }
}
