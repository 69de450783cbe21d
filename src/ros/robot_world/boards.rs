//! Boards and door plates from the camera: the trigger, boards grown from its text
//! lines, plane fits on the matching depth frame, ids from the board tracker
//! (`tracker`), crops for the parser, and door plates (small one-line boards) read by
//! the same OCR.

use super::RosWorld;
use crate::perception::board_watch::{BoardTracker, Panel};
use crate::perception::detect::Detection;
use crate::perception::plane::{board_plane, cut_by_frame};
use crate::sim::perception::ReadError;
use crate::world::{SignReading, SignSighting};
use std::time::{Duration, Instant};

/// The trigger runs on frames scaled down to this width while the robot drives (its
/// cost bounded whatever the camera); boards are cropped for reading from the full frame.
const TRIGGER_MAX_WIDTH_PX: u32 = 640;
/// At a reading viewpoint (the robot stands still) the trigger runs on frames scaled to
/// this width, up or down: a board 2.5-3.4 m away is 150-320 px wide in a 640 or 1280
/// px frame, and at 640 px its text lines are too thin for the text detector, so the
/// board the robot came to read went undetected and an oblique view from the way there
/// was read instead.
const READING_TRIGGER_WIDTH_PX: u32 = 1280;

/// How the trigger sees a frame: scaled down to at most [`TRIGGER_MAX_WIDTH_PX`] while
/// the robot drives, scaled to [`READING_TRIGGER_WIDTH_PX`] at a reading viewpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum TriggerScale {
    Driving,
    Reading,
}

/// How long a read waits for a frame from the viewpoint that shows the whole board.
const VIEWPOINT_WAIT_S: u64 = 3;

/// At the reading viewpoint, a board detected this close to the wanted board's tracked
/// position is the wanted board (its plane fit from the viewpoint, head-on and near,
/// can land over a metre from the running mean of oblique views from afar).
const REACQUIRE_M: f64 = 1.5;

/// One processed camera frame: what the tracker made of it.
pub(super) struct ProcessedFrame {
    pub stamp_s: f64,
    pub rgb: image::RgbImage,
    pub boards: Vec<(Detection, i64)>,
}

impl RosWorld {
    /// Runs the trigger (on the frame scaled as `scale` says), detection,
    /// plane fits and the tracker on the newest frame, if it is newer than the last one
    /// processed.
    pub(super) fn process_newest_frame(&mut self, scale: TriggerScale) {
        self.drain_inputs();
        let Some(image) = self.latest_image.as_ref() else {
            return;
        };
        let stamp_s = image.header.stamp.as_secs_f64();
        if self
            .processed
            .as_ref()
            .is_some_and(|p| p.stamp_s >= stamp_s)
        {
            return;
        }
        let empty = |rgb| ProcessedFrame {
            stamp_s,
            rgb,
            boards: Vec::new(),
        };
        let Some(rgb) = crate::ros::watch::to_rgb(image) else {
            tracing::warn!(
                "camera frame in encoding {:?} skipped (rgb8, bgr8 and mono8 are read)",
                image.encoding
            );
            self.processed = Some(empty(image::RgbImage::new(1, 1)));
            self.sightings.clear();
            return;
        };
        self.stats.frames_processed += 1;
        let age_ms = (crate::ros::msgs::wall_stamp().as_secs_f64() - stamp_s) * 1e3;
        self.frame_age_ms.push(age_ms);
        let decided = match scale {
            TriggerScale::Driving => self.trigger.decide_at_most(&rgb, TRIGGER_MAX_WIDTH_PX),
            TriggerScale::Reading => self.trigger.decide_at_width(&rgb, READING_TRIGGER_WIDTH_PX),
        };
        let decision = match decided {
            Ok(d) => d,
            Err(e) => {
                tracing::warn!("trigger: {e}");
                self.processed = Some(empty(rgb));
                self.sightings.clear();
                return;
            }
        };
        self.trigger_ms.push(decision.total_ms);
        let mut boards = Vec::new();
        let mut sightings = Vec::new();
        if decision.fire {
            self.stats.trigger_fired += 1;
            let detected = self.grouping.boards_from_lines(&rgb, &decision.lines);
            self.stats.boards_detected += detected.len() as u64;
            let robot = self.odometry_at(stamp_s);
            match (self.depth_at(stamp_s), robot) {
                (Some(depth), Some(robot)) => {
                    for (i, board) in detected.into_iter().enumerate() {
                        let seen = match board_plane(
                            board.bbox,
                            &depth,
                            &self.intrinsics,
                            &robot,
                            self.settings.camera_height_m,
                            self.settings.seed ^ i as u64,
                        ) {
                            Ok(seen) => seen,
                            Err(e) => {
                                tracing::debug!("board plane fit failed: {e}");
                                self.stats.plane_fits_failed += 1;
                                continue;
                            }
                        };
                        if !crate::perception::plane::is_upright(&seen.plane) {
                            self.stats.boards_not_upright += 1;
                            continue;
                        }
                        let legible: Vec<&crate::perception::ocr::TextLine> = decision
                            .lines
                            .iter()
                            .filter(|l| l.confidence >= self.trigger.settings.min_confidence)
                            .collect();
                        let panel = Panel {
                            bbox_px: board.bbox,
                            frame_px: rgb.dimensions(),
                            plane: &seen.plane,
                        };
                        let now_s = self.connected_at.elapsed().as_secs_f64();
                        let Some(id) = self.watch.observe(panel, &legible, now_s) else {
                            continue;
                        };
                        if sightings.iter().any(|s: &SignSighting| s.track_id == id) {
                            continue;
                        }
                        self.best_views.offer(
                            id,
                            &rgb,
                            board.bbox,
                            seen.view_angle_deg,
                            Instant::now(),
                        );
                        boards.push((board, id));
                        sightings.push(SignSighting {
                            track_id: id,
                            distance_m: seen.distance_m,
                            view_angle_deg: seen.view_angle_deg,
                            plane: seen.plane,
                        });
                    }
                }
                _ => self.stats.frames_without_depth += 1,
            }
        }
        self.sightings = sightings;
        self.processed = Some(ProcessedFrame {
            stamp_s,
            rgb,
            boards,
        });
    }

    /// Door plates seen within `plate_radius_m` of where the robot stands (as read,
    /// each text once). A plate is read on the way to it: standing under it, the camera
    /// no longer sees it.
    pub(super) fn place_plates(&mut self) -> Vec<String> {
        self.process_newest_frame(TriggerScale::Driving);
        let Some(here) = self.odometry else {
            return Vec::new();
        };
        let now_s = self.connected_at.elapsed().as_secs_f64();
        let names =
            self.watch
                .plates_near([here.x_m, here.y_m], self.settings.plate_radius_m, now_s);
        if !names.is_empty() {
            self.stats.plate_readings += 1;
        }
        names
    }

    pub(super) fn sightings_now(&mut self) -> Vec<SignSighting> {
        self.process_newest_frame(TriggerScale::Driving);
        let fresh = self
            .processed
            .as_ref()
            .is_some_and(|p| crate::ros::msgs::wall_stamp().as_secs_f64() - p.stamp_s <= 2.0);
        if fresh {
            self.sightings.clone()
        } else {
            Vec::new()
        }
    }

    pub(super) fn read_sign(&mut self, track_id: i64) -> Result<SignReading, ReadError> {
        // A frame taken now, from the viewpoint (the robot has stopped there). One frame
        // is not enough: the trigger can miss the board in it, or the board can stand at
        // the frame's edge while the last turn settles, and a crop cut by the edge reads
        // as a different sign. So frames are taken until one shows the whole board.
        let wanted_at = self.watch.tracker().centroid(track_id);
        if self.watch.is_a_plate(track_id) {
            return Err(ReadError::NoCrop(format!(
                "board {track_id} is a door plate (a plate was seen where it hangs)"
            )));
        }
        // The trigger remembers regions in the pixels of the scale it ran at: it starts
        // afresh at the reading scale, and again when it goes back to driving.
        self.trigger.reset();
        let crop = self.crop_from_viewpoint(track_id, wanted_at);
        self.trigger.reset();
        let (crop, from_best_view) = crop?;
        self.stats.crops += 1;
        tracing::debug!(
            "board {track_id}: crop {} x {} px, robot at {:?}, board tracked at {:?}",
            crop.width(),
            crop.height(),
            self.odometry,
            wanted_at
        );
        if let Some(dir) = &self.settings.crops_dir {
            let path = dir.join(format!("crop_{:03}_sign{track_id}.png", self.stats.crops));
            if let Err(e) = crop.save(&path) {
                tracing::warn!("cannot save {}: {e}", path.display());
            }
        }
        // The best whole view on the way there is another view of the board: a parser
        // that fuses views reads the two together (one frame's blur spoils a line that
        // the other reads right). Not when the crop is that view.
        if !from_best_view {
            if let Some((view, _)) = self.best_views.get(track_id, Instant::now()) {
                let view = view.clone();
                self.perception.add_view(track_id, &view);
                self.stats.views_fused += 1;
            }
        }
        // The parser reads the crop's pixels: the robot has no floor-plan sign to look up.
        let reading = self.perception.read_unmapped_crop(track_id, &crop)?;
        self.publish_reading(&reading);
        Ok(reading)
    }

    /// A crop of board `track_id` from frames taken at its viewpoint (the trigger at the
    /// reading scale): the first frame that shows the whole board, or after
    /// [`VIEWPOINT_WAIT_S`] the best whole view of it on the way there.
    fn crop_from_viewpoint(
        &mut self,
        track_id: i64,
        wanted_at: Option<[f64; 3]>,
    ) -> Result<(image::RgbImage, bool), ReadError> {
        let asked = crate::ros::msgs::wall_stamp().as_secs_f64();
        let waiting = Instant::now();
        let mut why_not = "no camera frame came from the viewpoint".to_string();
        let mut frames_tried = 0u32;
        loop {
            let seen_before = self.processed.as_ref().map(|p| p.stamp_s);
            self.process_newest_frame(TriggerScale::Reading);
            if let Some(frame) = self.processed.as_ref() {
                let fresh = frame.stamp_s >= asked && Some(frame.stamp_s) != seen_before;
                if fresh {
                    frames_tried += 1;
                    match whole_board_box(frame, track_id, wanted_at, self.watch.tracker()) {
                        Ok([x1, y1, x2, y2]) => {
                            let crop =
                                image::imageops::crop_imm(&frame.rgb, x1, y1, x2 - x1, y2 - y1);
                            return Ok((crop.to_image(), false));
                        }
                        Err(reason) => why_not = reason,
                    }
                }
            }
            if waiting.elapsed() > Duration::from_secs(VIEWPOINT_WAIT_S) {
                self.viewpoint_missed(track_id, &why_not);
                // The robot stands where it should see the board and does not (a plane
                // estimated from afar put the viewpoint off, the board is out of the
                // frame): the best whole view of it on the way there is read instead.
                if let Some((crop, age)) = self.best_views.get(track_id, Instant::now()) {
                    tracing::info!(
                        "board {track_id}: {why_not}; reading its best view on the way there \
                         ({} px wide, {:.0} s old)",
                        crop.width(),
                        age.as_secs_f64()
                    );
                    let crop = crop.clone();
                    self.stats.reads_from_best_view += 1;
                    return Ok((crop, true));
                }
                return Err(ReadError::NoCrop(format!(
                    "{why_not} ({frames_tried} frames from the viewpoint in {VIEWPOINT_WAIT_S} s)"
                )));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Counts a viewpoint that did not show its board whole and logs where the robot
    /// stood; with `--crops`, keeps the last frame taken there (`viewpoint_NNN_signK.png`,
    /// the detected boards outlined), so a user can see what the robot saw.
    fn viewpoint_missed(&mut self, track_id: i64, why_not: &str) {
        let Some(frame) = self.processed.as_ref() else {
            return;
        };
        tracing::debug!(
            "board {track_id}: {why_not}; robot at {:?} (odometry), board tracked at {:?} \
             facing {:?}; the frame's boards {:?}",
            self.odometry,
            self.watch.tracker().centroid(track_id),
            self.watch.tracker().normal(track_id),
            frame
                .boards
                .iter()
                .map(|(d, id)| (*id, d.bbox, self.watch.tracker().centroid(*id)))
                .collect::<Vec<_>>()
        );
        self.stats.viewpoint_misses += 1;
        let Some(dir) = &self.settings.crops_dir else {
            return;
        };
        let mut rgb = frame.rgb.clone();
        for (board, _) in &frame.boards {
            outline(&mut rgb, board.bbox);
        }
        let path = dir.join(format!(
            "viewpoint_{:03}_sign{track_id}.png",
            self.stats.viewpoint_misses
        ));
        if let Err(e) = rgb.save(&path) {
            tracing::warn!("cannot save {}: {e}", path.display());
        }
    }
}

/// Draws a box's outline (two pixels wide, magenta) on a frame.
fn outline(rgb: &mut image::RgbImage, bbox: [f32; 4]) {
    let magenta = image::Rgb([255, 0, 255]);
    // Clamped to the frame first: the drawing walks every pixel of each edge.
    let (frame_w, frame_h) = (rgb.width() as f32, rgb.height() as f32);
    let [x1, y1, x2, y2] = [
        bbox[0].clamp(0.0, frame_w),
        bbox[1].clamp(0.0, frame_h),
        bbox[2].clamp(0.0, frame_w),
        bbox[3].clamp(0.0, frame_h),
    ];
    for inset in [0.0f32, 1.0] {
        let (x, y) = (x1 + inset, y1 + inset);
        let (w, h) = (x2 - x1 - 2.0 * inset, y2 - y1 - 2.0 * inset);
        if w >= 1.0 && h >= 1.0 {
            let rect = imageproc::rect::Rect::at(x as i32, y as i32).of_size(w as u32, h as u32);
            imageproc::drawing::draw_hollow_rect_mut(rgb, rect, magenta);
        }
    }
}

/// The pixel box of board `track_id` in `frame`, when the board was detected there and
/// stands clear of the frame's edges (a crop cut by an edge loses lines of the sign).
/// When the board is not among the frame's tracks by id, the detected board nearest its
/// tracked position `wanted_at` (within [`REACQUIRE_M`]) is taken for it.
fn whole_board_box(
    frame: &ProcessedFrame,
    track_id: i64,
    wanted_at: Option<[f64; 3]>,
    tracker: &BoardTracker,
) -> Result<[u32; 4], String> {
    let by_id = frame.boards.iter().find(|(_, id)| *id == track_id);
    let nearest = || {
        let at = wanted_at?;
        frame
            .boards
            .iter()
            .filter_map(|b| {
                let c = tracker.centroid(b.1)?;
                let d = (c[0] - at[0]).hypot(c[1] - at[1]);
                (d <= REACQUIRE_M).then_some((d, b))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, b)| b)
    };
    let Some((board, _)) = by_id.or_else(nearest) else {
        tracing::debug!(
            "board {track_id} (tracked at {wanted_at:?}) not in a frame from the viewpoint; \
             the frame shows {:?}",
            frame
                .boards
                .iter()
                .map(|(_, id)| (*id, tracker.centroid(*id)))
                .collect::<Vec<_>>()
        );
        return Err(format!(
            "board {track_id} was not detected from the viewpoint"
        ));
    };
    let (w, h) = frame.rgb.dimensions();
    if cut_by_frame(board.bbox, w, h) != (false, false) {
        return Err(format!("board {track_id} is cut by the frame's edge"));
    }
    let [x1, y1, x2, y2] = board.bbox.map(|v| v.max(0.0) as u32);
    if x2 <= x1 + 4 || y2 <= y1 + 4 {
        return Err(format!("board {track_id}: the detected box is degenerate"));
    }
    Ok([x1, y1, x2, y2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outline_marks_the_box_edges_and_survives_any_box() {
        let mut rgb = image::RgbImage::new(40, 30);
        outline(&mut rgb, [5.0, 5.0, 20.0, 15.0]);
        let magenta = image::Rgb([255, 0, 255]);
        assert_eq!(*rgb.get_pixel(5, 10), magenta);
        assert_eq!(*rgb.get_pixel(6, 10), magenta, "two pixels wide");
        assert_eq!(
            *rgb.get_pixel(12, 10),
            image::Rgb([0, 0, 0]),
            "inside left alone"
        );
        for bbox in [
            [-10.0, -10.0, 100.0, 100.0],
            [30.0, 20.0, 31.0, 21.0],
            [f32::NAN, 0.0, 5.0, 5.0],
            [0.0, 0.0, f32::INFINITY, 5.0],
            [10.0, 10.0, 5.0, 5.0],
        ] {
            outline(&mut rgb, bbox);
        }
    }
}
