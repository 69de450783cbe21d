//! Sign reading with no network: the offline reader ([`crate::perception::sign_reader`])
//! as a [`PerceptionModel`], and the views of each tracked board fused
//! ([`crate::perception::view_fusion`]) when a robot's tracker reads it.
//!
//! Why fuse here: a robot sees a board in several frames as it drives up to it, and one
//! frame's blur spoils a line that another reads right (on the real crops of
//! `fixtures/real_signs`, two views of a board fused read 86 % of the cues of crops 200 px
//! and wider right, one view 76 %). The ROS world keeps the best whole view of each board
//! on the way ([`PerceptionModel::add_view`]) and reads the viewpoint's crop fused with it
//! and with earlier reads of the same track.

use super::perception::{ModelError, PerceptionModel, ReadError, ViewGeometry};
use crate::floorplan::SignFeature;
use crate::perception::sign_reader::{OfflineSignReader, SignReadout};
use crate::perception::view_fusion::ViewFusion;
use crate::world::SignReading;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Tracked boards whose views are kept (the most recently read): a board's views are a
/// few readings, not crops, but a long mission passes many boards.
pub const MAX_FUSED_TRACKS: usize = 64;

/// The offline reader. In geometric missions, where no camera renders frames, the board
/// is drawn in its own style ([`crate::board_drawing::BoardStyle::for_sign`]) as the camera
/// would crop it from the viewpoint (foreshortened by the view angle, blurred with
/// distance).
pub struct OfflinePerception {
    pub reader: OfflineSignReader,
    /// Per tracked board, its views so far and when it was last read (a count of reads).
    tracks: BTreeMap<i64, (ViewFusion, u64)>,
    reads: u64,
}

impl OfflinePerception {
    /// The reader with the OCR models of [`crate::onnx_runtime::models_dir`].
    pub fn load(known_places: Vec<String>) -> Result<OfflinePerception, ModelError> {
        let ocr = crate::perception::ocr::OcrEngine::load(&crate::onnx_runtime::models_dir())
            .map_err(ModelError::OcrModels)?;
        Ok(OfflinePerception {
            reader: OfflineSignReader::new(ocr, known_places),
            tracks: BTreeMap::new(),
            reads: 0,
        })
    }

    fn readout(&mut self, crop: &image::RgbImage) -> Result<SignReadout, ReadError> {
        self.reader.read(crop).map_err(ReadError::Offline)
    }

    fn reading(track_id: i64, readout: SignReadout) -> Result<SignReading, ReadError> {
        if readout.cues.is_empty() {
            return Err(ReadError::NothingRead);
        }
        Ok(SignReading {
            track_id,
            cues: readout.cues.into_iter().map(|c| c.cue).collect(),
            errors: Vec::new(),
        })
    }

    /// `readout` of a crop of tracked board `track_id` added to the board's views; the
    /// views' fused cues.
    fn fuse(
        &mut self,
        track_id: i64,
        readout: &SignReadout,
        crop: &image::RgbImage,
    ) -> SignReadout {
        self.reads += 1;
        let reads = self.reads;
        let (fusion, last) = self
            .tracks
            .entry(track_id)
            .or_insert_with(|| (ViewFusion::new(), reads));
        fusion.add(readout, crop.width(), crop.height());
        *last = reads;
        let fused = SignReadout {
            cues: fusion.fused(),
            ..readout.clone()
        };
        while self.tracks.len() > MAX_FUSED_TRACKS {
            let Some(oldest) = self
                .tracks
                .iter()
                .min_by_key(|(_, (_, at))| *at)
                .map(|(id, _)| *id)
            else {
                break;
            };
            self.tracks.remove(&oldest);
        }
        fused
    }

    /// How many views of tracked board `track_id` are kept.
    pub fn views_of(&self, track_id: i64) -> usize {
        self.tracks.get(&track_id).map_or(0, |(f, _)| f.len())
    }
}

impl PerceptionModel for OfflinePerception {
    fn name(&self) -> &'static str {
        "offline"
    }
    fn know_places(&mut self, places: &[String]) {
        self.reader.set_known_places(places.to_vec());
    }
    fn read(
        &mut self,
        sign: &SignFeature,
        view: ViewGeometry,
        rng: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        use crate::board_drawing::{effects::CropEffects, render_board_styled, BoardStyle};
        let board = render_board_styled(sign, 640, &BoardStyle::for_sign(sign));
        let mut effects = CropEffects::none();
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        effects.yaw_deg = (side * view.view_angle_deg).clamp(-60.0, 60.0) as f32;
        effects.blur_sigma_px = (0.15 * view.distance_m).clamp(0.0, 1.5) as f32;
        effects.noise_sigma = 3.0;
        let crop = effects.apply(&board, rng);
        let readout = self.readout(&crop)?;
        Self::reading(sign.id, readout)
    }

    fn read_crop(
        &mut self,
        sign: &SignFeature,
        _: ViewGeometry,
        crop: &image::RgbImage,
        _: &mut ChaCha8Rng,
    ) -> Result<SignReading, ReadError> {
        let readout = self.readout(crop)?;
        Self::reading(sign.id, readout)
    }

    fn add_view(&mut self, track_id: i64, crop: &image::RgbImage) {
        match self.readout(crop) {
            Ok(readout) => {
                self.fuse(track_id, &readout, crop);
            }
            Err(e) => tracing::debug!("board {track_id}: a view on the way not read: {e}"),
        }
    }

    fn read_unmapped_crop(
        &mut self,
        track_id: i64,
        crop: &image::RgbImage,
    ) -> Result<SignReading, ReadError> {
        let readout = self.readout(crop)?;
        let fused = self.fuse(track_id, &readout, crop);
        Self::reading(track_id, fused)
    }
}
