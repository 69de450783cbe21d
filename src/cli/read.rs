//! `signnav read IMAGE|DIR...`: sign crops to cues with the offline reader (no network):
//! text by OCR, arrows and pictograms by shape, paired by the layout rules. `--json`
//! writes `{"<image stem>": [cue, ...]}`, the readings format `eval recognition` scores.

use crate::cli::stdout::outln;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::onnx_runtime::models_dir;
use signnav::perception::ocr::OcrEngine;
use signnav::perception::sign_reader::{OfflineSignReader, SignReadout};
use signnav::perception::view_fusion::{self, ViewFusion};
use std::path::{Path, PathBuf};

/// The most images one call reads.
pub const MAX_IMAGES: usize = 100_000;

#[derive(Args, Debug)]
pub struct ReadArgs {
    /// Sign crops (PNG, JPEG), or folders of them.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Print (or write) JSON: readings keyed by image stem, with boxes and confidences.
    #[arg(long)]
    pub json: bool,
    /// Write the JSON here instead of stdout (implies --json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Snap readings to the places of this floor plan (as a robot that knows its building).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Shrink each image first so that its long side is at most this many pixels (boxes
    /// are then in the shrunk image's pixels): how well boards are read as a camera
    /// sees them from a few metres away.
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=10_000))]
    pub shrink_to_px: Option<u32>,
    /// Read each crop fused with the crops before it of the same board, at most this many
    /// views in all, as a robot reads a board it tracks over several frames. Crops of one
    /// board are named `<board>_<frame>[_<n>]` and are taken in name order.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=view_fusion::MAX_VIEWS as i64))]
    pub fuse_views: Option<u32>,
}

/// The board a crop named `<board>_<frame>[_<n>]` is of: its stem without the trailing
/// groups of digits.
fn board_of(stem: &str) -> &str {
    let mut board = stem;
    while let Some((head, tail)) = board.rsplit_once('_') {
        if tail.is_empty() || !tail.chars().all(|c| c.is_ascii_digit()) || head.is_empty() {
            break;
        }
        board = head;
    }
    board
}

fn image_paths(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("listing {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                        matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg")
                    })
                })
                .collect();
            found.sort();
            out.extend(found);
        } else if p.exists() {
            // Not only regular files: a FIFO or a device is refused by name when loaded.
            out.push(p.clone());
        } else {
            return Err(BadInput(format!("no such image or folder: {}", p.display())).into());
        }
        if out.len() > MAX_IMAGES {
            return Err(BadInput(format!("more than {MAX_IMAGES} images")).into());
        }
    }
    if out.is_empty() {
        return Err(BadInput("no PNG or JPEG images found".into()).into());
    }
    Ok(out)
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

pub fn run(args: ReadArgs, quiet: bool) -> anyhow::Result<Outcome> {
    super::require_ocr_models()?;
    let paths = image_paths(&args.images)?;
    // Readings are keyed by file stem: two images of one stem would keep one reading.
    let mut by_stem = std::collections::BTreeMap::new();
    for path in &paths {
        if let Some(first) = by_stem.insert(stem(path), path) {
            return Err(BadInput(format!(
                "{} and {} are both read as {:?} (readings are keyed by file name): \
                 rename one or read them apart",
                first.display(),
                path.display(),
                stem(path)
            ))
            .into());
        }
    }
    super::run_files::RunFiles::new()
        .inputs("IMAGES", &paths)
        .input("--map", args.map.as_deref())
        .output("--out", args.out.as_deref())
        .check()?;
    let known = super::map_place_names(args.map.as_deref())?;
    let ocr = OcrEngine::load(&models_dir()).context("loading the OCR models")?;
    let mut reader = OfflineSignReader::new(ocr, known);
    let json = args.json || args.out.is_some();
    let bar = super::progress_bar(paths.len() as u64, "images", quiet || paths.len() < 5);
    let mut readings = serde_json::Map::new();
    let mut read_ms = Vec::new();
    let mut tracks: std::collections::HashMap<String, ViewFusion> = Default::default();
    for path in &paths {
        let mut image = super::ocr::load_rgb(path)?;
        if let Some(long_px) = args.shrink_to_px {
            image = shrink_to(&image, long_px);
        }
        let started = std::time::Instant::now();
        let mut readout: SignReadout = reader
            .read(&image)
            .with_context(|| format!("reading {}", path.display()))?;
        read_ms.push(started.elapsed().as_secs_f64() * 1e3);
        if let Some(k) = args.fuse_views {
            // Views of one board: this crop and the k - 1 before it, in name order.
            let fusion = tracks
                .entry(board_of(&stem(path)).to_string())
                .or_insert_with(|| ViewFusion::with_max_views(k as usize));
            fusion.add(&readout, image.width(), image.height());
            readout.cues = fusion.fused();
        }
        bar.inc(1);
        if json {
            readings.insert(stem(path), serde_json::to_value(&readout.cues)?);
        } else {
            bar.suspend(|| print_readout(path, &readout))?;
        }
    }
    bar.finish_and_clear();
    if json {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(readings))?;
        super::write_output(args.out.as_deref().unwrap_or(Path::new("-")), &text)?;
    }
    if !quiet {
        read_ms.sort_by(f64::total_cmp);
        eprintln!(
            "{} images; read time median {:.0} ms, 90th percentile {:.0} ms",
            paths.len(),
            signnav::stats::percentile(&read_ms, 0.5).unwrap_or(0.0),
            signnav::stats::percentile(&read_ms, 0.9).unwrap_or(0.0)
        );
    }
    Ok(Outcome::Success)
}

/// `image` scaled down (never up) so that its long side is at most `long_px`.
fn shrink_to(image: &image::RgbImage, long_px: u32) -> image::RgbImage {
    let long_side = image.width().max(image.height());
    if long_side <= long_px {
        return image.clone();
    }
    let k = f64::from(long_px) / f64::from(long_side);
    let w = ((f64::from(image.width()) * k).round() as u32).max(1);
    let h = ((f64::from(image.height()) * k).round() as u32).max(1);
    image::imageops::resize(image, w, h, image::imageops::FilterType::Triangle)
}

fn print_readout(path: &Path, r: &SignReadout) -> Result<(), crate::cli::stdout::StdoutError> {
    outln!("{}", path.display())?;
    if r.cues.is_empty() {
        outln!("  (no cue read)")?;
    }
    for c in &r.cues {
        let dirs: Vec<&str> = c.cue.dir.iter().map(|d| d.label()).collect();
        let [x1, y1, x2, y2] = c.box_px;
        outln!(
            "  {:<32} {:<24} {:<6} {:.2}  [{x1:.0},{y1:.0} {x2:.0},{y2:.0}]",
            c.cue.place,
            dirs.join("+"),
            format!("{:?}", c.cue.label).to_lowercase(),
            c.confidence
        )?;
    }
    for t in &r.translations {
        outln!("  (translation: {t})")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crops_of_one_board_are_told_by_their_names() {
        assert_eq!(board_of("umn_b_0320_0"), "umn_b");
        assert_eq!(board_of("umn_c_0678"), "umn_c");
        assert_eq!(board_of("gen2027-00027_0"), "gen2027-00027");
        assert_eq!(board_of("lobby"), "lobby");
        assert_eq!(board_of("_12"), "_12");
    }

    #[test]
    fn shrinking_keeps_the_aspect_and_never_enlarges() {
        let image = image::RgbImage::new(640, 320);
        assert_eq!(shrink_to(&image, 300).dimensions(), (300, 150));
        assert_eq!(shrink_to(&image, 1000).dimensions(), (640, 320));
        let tall = image::RgbImage::new(10, 400);
        assert_eq!(shrink_to(&tall, 200).dimensions(), (5, 200));
    }
}
