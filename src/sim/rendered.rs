//! The `rendered` camera of the simulator: instead of deciding geometrically which boards
//! the robot sees, it renders RGB and depth frames and runs the real perception chain on
//! them: trigger (OCR) -> board detection (text lines grown into panels) -> plane fit on
//! the board's depth pixels -> (servo, by the mission) -> crop -> parse.
//!
//! Boards are tracked as a robot's tracker does, by their fitted plane in the odometry
//! frame, and reach the core with tracker ids, false detections included. The door
//! plates of `sim::plates` are drawn beside the doors and told from boards by the part
//! the ROS world uses ([`crate::perception::board_watch`]): a plate is read from pixels,
//! where the frames showed it, never from the plan. No ground truth is used to decide
//! what a board is; `SimWorld` asks which floor-plan sign a board is only when a
//! simulated parser reads it, and counts how often that was so
//! (`RenderedStats::reads_of_matched_signs`).

use super::camera_render::{CameraPose, RenderedFrame, SceneRenderer};
use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::floorplan::SignFeature;
use crate::geometry::Pose2;
use crate::onnx_runtime::OnnxError;
use crate::perception::board_watch::{BoardWatch, Panel};
use crate::perception::detect::{BoardGrouping, Detection};
use crate::perception::ocr::{OcrEngine, TextLine};
use crate::perception::plane::board_plane;
use crate::perception::trigger::SignTrigger;
use crate::world::SignSighting;
use image::RgbImage;
use std::path::PathBuf;

/// Counted here, declared with the mission report it goes into (the core crate).
pub use crate::mission::report::RenderedStats;

/// Why the camera gave no crop of a tracked board from the viewpoint.
#[derive(Debug, thiserror::Error)]
pub enum CropError {
    #[error("no board is tracked as {track_id}")]
    NotTracked { track_id: i64 },
    #[error("the trigger saw no legible text from the viewpoint")]
    NoLegibleText,
    #[error(transparent)]
    Onnx(#[from] OnnxError),
    #[error("board {track_id} was not detected from the viewpoint")]
    NotDetected { track_id: i64 },
    #[error("board {track_id} is cut by the frame's edge")]
    CutByFrame { track_id: i64 },
    #[error("board {track_id}: the detected box is degenerate")]
    DegenerateBox { track_id: i64 },
}

pub struct RenderedCamera {
    renderer: SceneRenderer,
    trigger: SignTrigger,
    grouping: BoardGrouping,
    /// Simulated seconds between rendered frames (the trigger's rate).
    pub period_s: f64,
    last_frame_s: Option<f64>,
    cached: Vec<SignSighting>,
    frames_dir: Option<PathBuf>,
    stats: RenderedStats,
    trigger_ms: Vec<f64>,
    /// The board tracker and the door plates seen (the same part the ROS world uses).
    watch: BoardWatch,
    /// Door plates the camera draws beside the doors (`sim::plates`; the plan's boards
    /// are drawn from the plan).
    door_plates: Vec<SignFeature>,
    /// Told every rendered frame (`mission --mcap`).
    frame_sink: Option<FrameSink>,
}

/// The boards detected in a frame and its legible text lines.
type Found = (Vec<Detection>, Vec<TextLine>);

/// Receives every rendered frame: its RGB and its depth (metres per pixel, row-major).
pub type FrameSink = Box<dyn FnMut(&RgbImage, &[f32]) + Send>;

impl RenderedCamera {
    /// The camera with boards of `look` (varied by default).
    pub fn with_board_look(mut self, look: crate::sim::camera_render::BoardLook) -> Self {
        self.renderer.board_look = look;
        self
    }

    pub fn new(
        models_dir: &std::path::Path,
        known_places: Vec<String>,
        frames_dir: Option<PathBuf>,
    ) -> Result<Self, OnnxError> {
        let ocr = OcrEngine::load(models_dir)?;
        if let Some(dir) = &frames_dir {
            std::fs::create_dir_all(dir).map_err(|e| OnnxError::Model {
                model: dir.display().to_string(),
                reason: format!("cannot create the frames folder: {e}"),
            })?;
        }
        Ok(RenderedCamera {
            renderer: SceneRenderer::new(),
            trigger: SignTrigger::new(ocr, known_places),
            grouping: BoardGrouping::default(),
            period_s: 0.5,
            last_frame_s: None,
            cached: Vec::new(),
            frames_dir,
            stats: RenderedStats::default(),
            trigger_ms: Vec::new(),
            watch: BoardWatch::default(),
            door_plates: Vec::new(),
            frame_sink: None,
        })
    }

    /// The robot stopped moving: the next question renders a frame, whenever the last
    /// one was (a camera streams frames; a robot that stopped turning reads the one that
    /// shows where it looks now).
    pub fn settled(&mut self) {
        self.last_frame_s = None;
    }

    /// The camera draws these door plates (`sim::plates::door_plates`) in its frames.
    pub fn set_door_plates(&mut self, plates: Vec<SignFeature>) {
        self.door_plates = plates;
    }

    /// Called with every frame rendered (for a run's MCAP).
    pub fn on_frame(&mut self, sink: FrameSink) {
        self.frame_sink = Some(sink);
    }

    pub fn stats(&self) -> RenderedStats {
        let mut s = self.stats.clone();
        let mut t = self.trigger_ms.clone();
        t.sort_by(f64::total_cmp);
        s.trigger_ms_median = crate::stats::percentile(&t, 0.5);
        s.board_tracks = self.watch.tracker().len();
        let counts = self.watch.counts();
        s.plates_seen = counts.plates_seen as usize;
        s.plates_seen_again = counts.plates_seen_again as usize;
        s
    }

    /// Boards the camera sees and reads as signs, in the odometry frame. Renders at most
    /// one frame per `period_s` of simulated time and repeats the last answer in between.
    #[allow(clippy::too_many_arguments)]
    pub fn sightings(
        &mut self,
        plan: &FloorPlan,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        odometry: &Pose2,
        clock_s: f64,
    ) -> Vec<SignSighting> {
        if let Some(last) = self.last_frame_s {
            if clock_s - last < self.period_s {
                return self.cached.clone();
            }
        }
        self.last_frame_s = Some(clock_s);
        let frame = self.renderer.render(plan, k, camera, &self.door_plates);
        self.stats.frames += 1;
        if let Some(sink) = self.frame_sink.as_mut() {
            sink(&frame.rgb, &frame.depth_m);
        }
        let (boards, legible) = match self.detect(&frame) {
            Ok(Some(found)) => found,
            Ok(None) => {
                self.save(&frame, "frame", None);
                self.cached.clear();
                return Vec::new();
            }
            Err(e) => {
                tracing::warn!("rendered camera: {e}");
                self.cached.clear();
                return Vec::new();
            }
        };
        self.save(&frame, "frame", None);
        let mut out = Vec::new();
        let legible: Vec<&TextLine> = legible.iter().collect();
        let frame_px = frame.rgb.dimensions();
        for (board, seen) in self.planes_of(&frame, k, camera, odometry, &boards) {
            let panel = Panel {
                bbox_px: board.bbox,
                frame_px,
                plane: &seen.plane,
            };
            let Some(track_id) = self.watch.observe(panel, &legible, clock_s) else {
                continue;
            };
            if out.iter().any(|s: &SignSighting| s.track_id == track_id) {
                continue;
            }
            out.push(SignSighting {
                track_id,
                distance_m: seen.distance_m,
                view_angle_deg: seen.view_angle_deg,
                plane: seen.plane,
            });
        }
        self.cached = out.clone();
        out
    }

    /// The plane (odometry frame) of each detected board whose depth pixels fit one.
    fn planes_of(
        &mut self,
        frame: &RenderedFrame,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        odometry: &Pose2,
        boards: &[Detection],
    ) -> Vec<(Detection, crate::perception::plane::BoardPlane)> {
        let depth = frame.depth_image();
        let mut out = Vec::new();
        for (i, board) in boards.iter().enumerate() {
            match board_plane(board.bbox, &depth, k, odometry, camera.height_m, i as u64) {
                Ok(seen) if !crate::perception::plane::is_upright(&seen.plane) => {
                    self.stats.boards_not_upright += 1;
                }
                Ok(seen) => out.push((board.clone(), seen)),
                Err(e) => {
                    tracing::debug!("board {i}: plane fit failed: {e}");
                    self.stats.plane_fits_failed += 1;
                }
            }
        }
        out
    }

    /// Where the tracked board `track_id` hangs (odometry frame).
    pub fn track_centroid(&self, track_id: i64) -> Option<[f64; 3]> {
        self.watch.tracker().centroid(track_id)
    }

    /// The text of the door plates seen within `radius_m` of `here_m` (odometry frame),
    /// as the ROS world reads them; counted when one is.
    pub fn plates_near(&mut self, here_m: [f64; 2], radius_m: f64, now_s: f64) -> Vec<String> {
        let names = self.watch.plates_near(here_m, radius_m, now_s);
        if !names.is_empty() {
            self.stats.plate_readings += 1;
        }
        names
    }

    /// Counts a read, by whether the board turned out to be a floor-plan sign.
    pub fn count_read(&mut self, matched_sign: bool) {
        if matched_sign {
            self.stats.reads_of_matched_signs += 1;
        } else {
            self.stats.reads_of_unmatched_boards += 1;
        }
    }

    /// The camera's crop of the tracked board `track_id` from where the robot stands now:
    /// the detected board the tracker takes for that track.
    pub fn crop_of_track(
        &mut self,
        plan: &FloorPlan,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        odometry: &Pose2,
        track_id: i64,
        clock_s: f64,
    ) -> Result<RgbImage, CropError> {
        if self.track_centroid(track_id).is_none() {
            return Err(CropError::NotTracked { track_id });
        }
        let frame = self.renderer.render(plan, k, camera, &self.door_plates);
        self.stats.frames += 1;
        let (boards, legible) = match self.detect(&frame) {
            Ok(Some(found)) => found,
            Ok(None) => return Err(CropError::NoLegibleText),
            Err(e) => return Err(CropError::Onnx(e)),
        };
        let legible: Vec<&TextLine> = legible.iter().collect();
        let frame_px = frame.rgb.dimensions();
        let mut found = None;
        for (board, seen) in self.planes_of(&frame, k, camera, odometry, &boards) {
            let panel = Panel {
                bbox_px: board.bbox,
                frame_px,
                plane: &seen.plane,
            };
            if self.watch.observe(panel, &legible, clock_s) == Some(track_id) {
                found = Some(board);
                break;
            }
        }
        let Some(board) = found else {
            return Err(CropError::NotDetected { track_id });
        };
        let (w, h) = frame.rgb.dimensions();
        // A crop cut by the frame's edge has lost lines of the sign; the next look plans
        // its viewpoint from this sighting, which takes the board to be larger than it looks.
        if crate::perception::plane::cut_by_frame(board.bbox, w, h) != (false, false) {
            return Err(CropError::CutByFrame { track_id });
        }
        let [x1, y1, x2, y2] = board.bbox.map(|v| v.max(0.0) as u32);
        let (x2, y2) = (x2.min(w), y2.min(h));
        if x2 <= x1 + 4 || y2 <= y1 + 4 {
            return Err(CropError::DegenerateBox { track_id });
        }
        let crop = image::imageops::crop_imm(&frame.rgb, x1, y1, x2 - x1, y2 - y1).to_image();
        self.stats.crops += 1;
        self.save(&frame, "read", Some((track_id, &crop)));
        Ok(crop)
    }

    /// Trigger, then boards from its lines, with the lines read legibly (confidence at
    /// least the trigger's); `None` when the trigger does not fire.
    fn detect(&mut self, frame: &RenderedFrame) -> Result<Option<Found>, OnnxError> {
        self.trigger.reset();
        let decision = self.trigger.decide(&frame.rgb)?;
        self.trigger_ms.push(decision.total_ms);
        if !decision.fire {
            return Ok(None);
        }
        self.stats.fired += 1;
        let boards = self.grouping.boards_from_lines(&frame.rgb, &decision.lines);
        self.stats.boards_detected += boards.len();
        let min_confidence = self.trigger.settings.min_confidence;
        let legible = decision
            .lines
            .into_iter()
            .filter(|l| l.confidence >= min_confidence)
            .collect();
        Ok(Some((boards, legible)))
    }

    fn save(&self, frame: &RenderedFrame, what: &str, crop: Option<(i64, &RgbImage)>) {
        let Some(dir) = &self.frames_dir else {
            return;
        };
        let n = self.stats.frames;
        let result = frame
            .rgb
            .save(dir.join(format!("{what}_{n:05}_rgb.png")))
            .and_then(|()| {
                frame
                    .depth_png_mm()
                    .save(dir.join(format!("{what}_{n:05}_depth_mm.png")))
            })
            .and_then(|()| {
                frame
                    .depth_preview(DEPTH_PREVIEW_FAR_M)
                    .save(dir.join(format!("{what}_{n:05}_depth_preview.png")))
            })
            .and_then(|()| match crop {
                Some((id, crop)) => {
                    crop.save(dir.join(format!("{what}_{n:05}_board{id}_crop.png")))
                }
                None => Ok(()),
            });
        if let Err(e) = result {
            tracing::warn!("cannot save frame {n} to {}: {e}", dir.display());
        }
    }
}

/// The depth previews saved with `--frames` colour 0 to this many metres (red near, blue far).
const DEPTH_PREVIEW_FAR_M: f64 = 12.0;
