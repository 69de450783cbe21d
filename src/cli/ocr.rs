//! `signnav ocr IMAGE`: the text lines PP-OCRv6 tiny reads in an image.

use crate::cli::stdout::outln;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::onnx_runtime::models_dir;
use signnav::perception::ocr::OcrEngine;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct OcrArgs {
    /// Any image the `image` crate reads (PNG, JPEG), any size.
    pub image: PathBuf,
    /// Print JSON (lines with quadrilaterals, strings, confidences, timings).
    #[arg(long)]
    pub json: bool,
}

/// An image file as RGB, its format told by its first bytes (a JPEG named `.png` is a
/// JPEG); only regular files of at most `MAX_IMAGE_FILE_BYTES`, decoded within the image
/// crate's default memory limits.
pub(crate) fn load_rgb(path: &std::path::Path) -> anyhow::Result<image::RgbImage> {
    let cannot =
        |e: &dyn std::fmt::Display| BadInput(format!("cannot read image {}: {e}", path.display()));
    let bytes = signnav::input_file::read(path, signnav::input_file::MAX_IMAGE_FILE_BYTES)
        .map_err(|e| cannot(&e))?;
    let image = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| cannot(&e))?
        .decode()
        .map_err(|e| cannot(&e))?;
    Ok(image.to_rgb8())
}

pub fn run(args: OcrArgs) -> anyhow::Result<Outcome> {
    super::require_ocr_models()?;
    let image = load_rgb(&args.image)?;
    let mut ocr = OcrEngine::load(&models_dir()).context("loading the OCR models")?;
    let lines = ocr.read(&image).context("running OCR")?;
    if args.json {
        let out = serde_json::json!({
            "image": args.image.display().to_string(),
            "width": image.width(),
            "height": image.height(),
            "lines": lines,
            "timings": ocr.last_timings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
    } else {
        for line in &lines {
            let [x1, y1, x2, y2] = line.bounds_px();
            outln!(
                "{:.2}  [{x1:.0},{y1:.0} {x2:.0},{y2:.0}]  {}",
                line.confidence,
                line.text
            )?;
        }
        eprintln!(
            "{} lines; detection {:.1} ms, recognition {:.1} ms",
            lines.len(),
            ocr.last_timings.det_ms,
            ocr.last_timings.rec_ms
        );
    }
    Ok(Outcome::Success)
}
