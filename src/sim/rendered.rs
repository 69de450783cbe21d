//! The `rendered` camera of the simulator: instead of deciding geometrically which boards
//! the robot sees, it renders RGB and depth frames and runs the real perception chain on
//! them: trigger (OCR) -> board detection (text lines grown into panels) -> plane fit on
//! the board's depth pixels -> (servo, by the mission) -> crop -> parse.
//!
//! The one thing it takes from ground truth is which map sign a detected board is (by
//! overlap with the board's projection), the job a tracker does on a robot, so that
//! readings keep the map's sign ids in reports and replays.

use super::camera_render::{CameraPose, RenderedFrame, SceneRenderer};
use crate::camera::CameraIntrinsics;
use crate::floorplan::{FloorPlan, SignFeature};
use crate::geometry::Pose2;
use crate::onnx_runtime::OnnxError;
use crate::perception::detect::{BoardGrouping, Detection};
use crate::perception::ocr::OcrEngine;
use crate::perception::plane::board_plane;
use crate::perception::trigger::{iou, SignTrigger};
use crate::world::SignSighting;
use image::RgbImage;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Counts over a run, for the report and for people wondering what the camera did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RenderedStats {
    pub frames: usize,
    pub fired: usize,
    pub boards_detected: usize,
    pub boards_matched_to_signs: usize,
    pub plane_fits_failed: usize,
    pub crops: usize,
    pub trigger_ms_median: Option<f64>,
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
}

impl RenderedCamera {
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
        })
    }

    pub fn stats(&self) -> RenderedStats {
        let mut s = self.stats.clone();
        let mut t = self.trigger_ms.clone();
        t.sort_by(f64::total_cmp);
        s.trigger_ms_median = crate::bench::percentile(&t, 0.5);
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
        let frame = self.renderer.render(plan, k, camera, &[]);
        self.stats.frames += 1;
        let boards = match self.detect(&frame) {
            Ok(Some(boards)) => boards,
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
        for (board, sign) in self.match_to_signs(plan, k, camera, &boards) {
            let seen = match board_plane(
                board.bbox,
                &frame.depth_image(),
                k,
                odometry,
                camera.height_m,
                sign.id as u64,
            ) {
                Ok(seen) => seen,
                Err(e) => {
                    tracing::debug!("sign {}: plane fit failed: {e}", sign.id);
                    self.stats.plane_fits_failed += 1;
                    continue;
                }
            };
            out.push(SignSighting {
                track_id: sign.id,
                distance_m: seen.distance_m,
                view_angle_deg: seen.view_angle_deg,
                plane: seen.plane,
            });
        }
        self.cached = out.clone();
        out
    }

    /// The camera's crop of `sign` from where the robot stands now.
    pub fn crop_of(
        &mut self,
        plan: &FloorPlan,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        sign: &SignFeature,
    ) -> Result<RgbImage, String> {
        let frame = self.renderer.render(plan, k, camera, &[]);
        self.stats.frames += 1;
        let boards = match self.detect(&frame) {
            Ok(Some(boards)) => boards,
            Ok(None) => return Err("the trigger saw no legible text from the viewpoint".into()),
            Err(e) => return Err(e.to_string()),
        };
        let matched = self.match_to_signs(plan, k, camera, &boards);
        let Some((board, _)) = matched.iter().find(|(_, s)| s.id == sign.id) else {
            return Err(format!(
                "sign {} was not detected from the viewpoint",
                sign.id
            ));
        };
        let [x1, y1, x2, y2] = board.bbox.map(|v| v.max(0.0) as u32);
        let (w, h) = frame.rgb.dimensions();
        let (x2, y2) = (x2.min(w), y2.min(h));
        if x2 <= x1 + 4 || y2 <= y1 + 4 {
            return Err(format!("sign {}: the detected box is degenerate", sign.id));
        }
        let crop = image::imageops::crop_imm(&frame.rgb, x1, y1, x2 - x1, y2 - y1).to_image();
        self.stats.crops += 1;
        self.save(&frame, "read", Some((sign.id, &crop)));
        Ok(crop)
    }

    /// Trigger, then boards from its lines; `None` when the trigger does not fire.
    fn detect(&mut self, frame: &RenderedFrame) -> Result<Option<Vec<Detection>>, OnnxError> {
        self.trigger.reset();
        let decision = self.trigger.decide(&frame.rgb)?;
        self.trigger_ms.push(decision.total_ms);
        if !decision.fire {
            return Ok(None);
        }
        self.stats.fired += 1;
        let boards = self.grouping.boards_from_lines(&frame.rgb, &decision.lines);
        self.stats.boards_detected += boards.len();
        Ok(Some(boards))
    }

    fn match_to_signs<'p>(
        &mut self,
        plan: &'p FloorPlan,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        boards: &[Detection],
    ) -> Vec<(Detection, &'p SignFeature)> {
        let mut out: Vec<(Detection, &SignFeature)> = Vec::new();
        for board in boards {
            let best = plan
                .signs
                .iter()
                .filter(|s| s.level == camera.level)
                .filter_map(|s| {
                    let b = SceneRenderer::board_bounds_px(s, k, camera)?;
                    let score = iou(&b.map(|v| v as f32), &board.bbox);
                    (score >= 0.3).then_some((score, s))
                })
                .max_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((_, sign)) = best {
                if !out.iter().any(|(_, s)| s.id == sign.id) {
                    out.push((board.clone(), sign));
                }
            }
        }
        self.stats.boards_matched_to_signs += out.len();
        out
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
            .and_then(|()| match crop {
                Some((id, crop)) => crop.save(dir.join(format!("{what}_{n:05}_sign{id}_crop.png"))),
                None => Ok(()),
            });
        if let Err(e) = result {
            tracing::warn!("cannot save frame {n} to {}: {e}", dir.display());
        }
    }
}
