//! Per-cue scores by crop width (`signnav eval cues`): of the ground truth's text cues,
//! how many a reader got with the right text, and with the right text and direction, in
//! bins of the crop's width in pixels.
//!
//! Why beside the paper's metrics: those score whole signs (a sign is right or not) and
//! pair names by similarity; a robot acts on single cues, and how well it reads them
//! depends first on how many pixels the board has (a 120 px crop is a board read from
//! too far away, which the servo's reading viewpoint is there to avoid). Text is compared
//! as the paper's exact rule does (upper case, spaces removed); directions as labels.

use super::recognition::{load_ground_truth, load_predictions, ItemProblem};
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// Crop width bins, in pixels: `[lower, upper)`.
pub const WIDTH_BINS_PX: [(u32, u32); 4] = [(0, 150), (150, 200), (200, 300), (300, u32::MAX)];

/// One bin's counts.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BinScore {
    pub label: String,
    pub crops: usize,
    pub cues: usize,
    pub text_right: usize,
    pub text_and_direction_right: usize,
}

impl BinScore {
    pub fn share(&self) -> f64 {
        if self.cues == 0 {
            0.0
        } else {
            self.text_and_direction_right as f64 / self.cues as f64
        }
    }
}

/// The table: every bin, all crops, and crops of 200 px and wider.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct CueTable {
    pub bins: Vec<BinScore>,
    pub all: BinScore,
    pub wide: BinScore,
    /// Crops whose image could not be opened (scored in `all`, in no bin).
    pub missing_images: Vec<String>,
    pub problems: Vec<ItemProblem>,
}

/// The width of the crop image for `key` under `images` (`.jpg`, `.jpeg` or `.png`).
fn crop_width(images: &Path, key: &str) -> Option<u32> {
    ["jpg", "jpeg", "png"]
        .iter()
        .find_map(|ext| image::image_dimensions(images.join(format!("{key}.{ext}"))).ok())
        .map(|(w, _)| w)
}

/// Scores `pred` against `gt` (the paper's formats) cue by cue, crops found under `images`.
pub fn score_cues(gt: &Value, pred: &Value, images: &Path) -> CueTable {
    let mut problems = Vec::new();
    let truth = load_ground_truth(gt, false, &mut problems);
    let read = load_predictions(pred, false, &mut problems);
    let mut table = CueTable {
        bins: WIDTH_BINS_PX
            .iter()
            .map(|&(lo, hi)| BinScore {
                label: if hi == u32::MAX {
                    format!(">= {lo} px")
                } else {
                    format!("{lo}-{} px", hi - 1)
                },
                ..BinScore::default()
            })
            .collect(),
        all: BinScore {
            label: "all".into(),
            ..BinScore::default()
        },
        wide: BinScore {
            label: ">= 200 px".into(),
            ..BinScore::default()
        },
        ..CueTable::default()
    };
    for (key, (sign, _)) in &truth {
        let width = crop_width(images, key);
        if width.is_none() {
            table.missing_images.push(key.clone());
        }
        let predicted = read.get(key);
        let bin = width.and_then(|w| WIDTH_BINS_PX.iter().position(|&(lo, hi)| w >= lo && w < hi));
        let wide = width.is_some_and(|w| w >= 200);
        table.all.crops += 1;
        if let Some(b) = bin {
            table.bins[b].crops += 1;
        }
        if wide {
            table.wide.crops += 1;
        }
        for (name, direction) in &sign.text.0 {
            let got = predicted.and_then(|p| p.text.0.iter().find(|(n, _)| n == name));
            let text_right = got.is_some();
            let both_right = got.is_some_and(|(_, d)| d == direction);
            let count = |score: &mut BinScore| {
                score.cues += 1;
                score.text_right += usize::from(text_right);
                score.text_and_direction_right += usize::from(both_right);
            };
            count(&mut table.all);
            if let Some(b) = bin {
                count(&mut table.bins[b]);
            }
            if wide {
                count(&mut table.wide);
            }
        }
    }
    table.problems = problems;
    table
}

impl std::fmt::Display for CueTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "| crop width | crops | cues | text right | text and direction right |"
        )?;
        writeln!(f, "| --- | --- | --- | --- | --- |")?;
        for b in self.bins.iter().chain([&self.wide, &self.all]) {
            writeln!(
                f,
                "| {} | {} | {} | {} | {} ({:.1} %) |",
                b.label,
                b.crops,
                b.cues,
                b.text_right,
                b.text_and_direction_right,
                100.0 * b.share()
            )?;
        }
        if !self.missing_images.is_empty() {
            writeln!(
                f,
                "{} crops with no image found (in no width bin)",
                self.missing_images.len()
            )?;
        }
        if !self.problems.is_empty() {
            writeln!(
                f,
                "{} items with problems (see --json)",
                self.problems.len()
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two crops, one narrow and one wide: a cue with the right text and the wrong
    /// direction counts as text right only; a cue not read counts in neither.
    #[test]
    fn cues_are_scored_by_the_width_of_their_crop() {
        let dir = tempfile::tempdir().unwrap();
        image::RgbImage::new(120, 300)
            .save(dir.path().join("narrow_0.png"))
            .unwrap();
        image::RgbImage::new(320, 100)
            .save(dir.path().join("wide_0.jpg"))
            .unwrap();
        let gt = serde_json::json!([
            {"imagePath": "narrow.jpg", "annotation": [{"boundingBox": [0, 0, 1, 1],
              "text labels": {"Stairs": "left", "Lifts": "right"}, "symbol labels": {}, "mixed": {}}]},
            {"imagePath": "wide.jpg", "annotation": [{"boundingBox": [0, 0, 1, 1],
              "text labels": {"Rooms 2-203 to 2-276": "straight"}, "symbol labels": {}, "mixed": {}}]},
        ]);
        let pred = serde_json::json!({
            "narrow_0": [{"place": "Stairs", "label": "text", "dir": "right"}],
            "wide_0": [{"place": "Rooms 2-203 to 2-276", "label": "text", "dir": "straight"}],
        });
        let t = score_cues(&gt, &pred, dir.path());
        assert_eq!(
            (
                t.all.crops,
                t.all.cues,
                t.all.text_right,
                t.all.text_and_direction_right
            ),
            (2, 3, 2, 1)
        );
        assert_eq!(
            (
                t.bins[0].cues,
                t.bins[0].text_right,
                t.bins[0].text_and_direction_right
            ),
            (2, 1, 0)
        );
        assert_eq!((t.wide.cues, t.wide.text_and_direction_right), (1, 1));
        assert!(t.missing_images.is_empty());
        assert!(
            t.to_string()
                .contains("| >= 200 px | 1 | 1 | 1 | 1 (100.0 %) |"),
            "{t}"
        );
    }
}
