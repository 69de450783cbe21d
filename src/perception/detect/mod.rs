//! Sign detection: boxes with scores, in the layout `signnav eval detection` reads
//! (`{"image", "bbox": [x1, y1, x2, y2], "score"}`, `--box-format xyxy`).
//!
//! Three detectors behind one trait:
//! - [`BoardDetector`], built in and offline: signs are uniform panels with rows of text,
//!   so each OCR text line (arrow glyphs included) seeds a flood fill of the colour around
//!   it; the filled region's bounds are the board, and lines whose boards overlap are one
//!   board. Text painted straight on a wall or floor floods out of the frame and is dropped.
//!   A text box that overflows its panel (a door plate's name fills the plate) floods the
//!   colour between its glyphs instead, held to half its difference from the surround.
//! - [`OnnxDetector`], an adapter for open-vocabulary detectors exported to ONNX
//!   (GroundingDINO / OWL-ViT style): input and output tensor names, input size,
//!   normalisation, box layout, and the text prompt (token ids) are configuration.
//! - [`VlmDetector`]: boxes from a vision-language model, as the paper's Gemini variant
//!   (`box_2d` as `[ymin, xmin, ymax, xmax]` in 0..1000, or `bbox` in pixels).
//!
//! Each detector in its own file: `board` (the built-in one and its panel rules), `onnx`,
//! `vlm`; this file holds what they share.

mod board;
mod onnx;
mod vlm;

pub use board::{BoardDetector, BoardGrouping};
pub use onnx::{
    OnnxBoxLayout, OnnxDetector, OnnxDetectorConfig, MAX_ONNX_INPUT_SIDE_PX, MAX_PROMPT_TOKENS,
};
#[cfg(feature = "vlm")]
pub use vlm::VlmDetector;
pub use vlm::{parse_vlm_boxes, VlmBoxesError, VLM_DETECTION_PROMPT};

use crate::onnx_runtime::OnnxError;
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// A detected sign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// `[x1, y1, x2, y2]`, pixels.
    pub bbox: [f32; 4],
    pub score: f32,
}

#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    #[error(transparent)]
    Onnx(#[from] OnnxError),
    #[error("VLM detection: {0}")]
    Vlm(String),
    #[error("VLM detection: {0}")]
    VlmAnswer(#[from] VlmBoxesError),
    #[error("detector output: {0}")]
    Output(String),
    #[error("ONNX detector config: {0}")]
    Config(String),
}

pub trait SignDetector {
    fn name(&self) -> &'static str;
    fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectError>;
}

#[cfg(test)]
mod tests {
    use super::board::BoardGrouping;
    use super::*;
    use crate::perception::ocr::TextLine;

    fn text_line(bounds: [f32; 4], text: &str) -> TextLine {
        let [x0, y0, x1, y1] = bounds;
        TextLine {
            quad_px: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            box_score: 0.9,
            text: text.into(),
            confidence: 0.99,
        }
    }

    /// A light wall, brighter at the top (as the renderer lights it), with a panel at
    /// `panel` and dark glyph strokes at `glyphs`.
    fn wall_with_panel(panel: [u32; 4], panel_rgb: [u8; 3], glyphs: [u32; 4]) -> RgbImage {
        RgbImage::from_fn(400, 300, |x, y| {
            let inside = |b: [u32; 4]| x >= b[0] && x < b[2] && y >= b[1] && y < b[3];
            if inside(glyphs) && (x / 4) % 2 == 0 {
                image::Rgb([20, 40, 90])
            } else if inside(panel) {
                image::Rgb(panel_rgb)
            } else {
                let v = (228.0 - 30.0 * y as f32 / 300.0) as u8;
                image::Rgb([v, v, v.saturating_sub(5)])
            }
        })
    }

    #[test]
    fn a_white_plate_on_a_light_wall_is_its_own_board_though_its_text_box_overflows_it() {
        // The OCR box reaches past the plate's top, bottom and left edge: the ring around
        // it lies on the wall.
        let image = wall_with_panel([150, 100, 290, 140], [250, 250, 250], [160, 108, 260, 132]);
        let boards = BoardGrouping::default()
            .boards_from_lines(&image, &[text_line([146.0, 96.0, 265.0, 144.0], "Library")]);
        let [board] = boards.as_slice() else {
            panic!("{boards:?}")
        };
        let want = [150.0, 100.0, 290.0, 140.0];
        for (got, want) in board.bbox.iter().zip(want) {
            assert!((got - want).abs() <= 2.0, "{:?} vs {want:?}", board.bbox);
        }
    }

    #[test]
    fn a_board_with_margins_round_its_text_is_grouped_from_the_ring_as_before() {
        // A blue board, its text well inside: the ring is on the panel.
        let image = wall_with_panel([100, 60, 300, 200], [30, 60, 150], [130, 100, 250, 130]);
        let boards = BoardGrouping::default().boards_from_lines(
            &image,
            &[text_line([126.0, 96.0, 254.0, 134.0], "Radiology")],
        );
        let [board] = boards.as_slice() else {
            panic!("{boards:?}")
        };
        assert_eq!(board.bbox, [100.0, 60.0, 300.0, 200.0]);
    }

    #[test]
    fn vlm_boxes_in_both_conventions() {
        let d = parse_vlm_boxes(
            "Here:\n```json\n{\"signs\": [{\"box_2d\": [100, 250, 500, 750], \"score\": 0.9}]}\n```",
            640,
            480,
        )
        .unwrap();
        assert_eq!(
            d,
            vec![Detection {
                bbox: [160.0, 48.0, 480.0, 240.0],
                score: 0.9
            }]
        );
        let d = parse_vlm_boxes("[{\"bbox\": [1, 2, 30, 40]}]", 640, 480).unwrap();
        assert_eq!(d[0].bbox, [1.0, 2.0, 30.0, 40.0]);
        assert!(parse_vlm_boxes("{\"signs\": []}", 640, 480)
            .unwrap()
            .is_empty());
        assert_eq!(parse_vlm_boxes("no", 640, 480), Err(VlmBoxesError::NoJson));
        assert_eq!(
            parse_vlm_boxes("{\"boxes\": 3}", 640, 480),
            Err(VlmBoxesError::NoSignsList)
        );
        assert!(matches!(
            parse_vlm_boxes("[{\"box_2d\": [1, 2]}]", 640, 480),
            Err(VlmBoxesError::BoxWithoutCorners { .. })
        ));
    }
}
