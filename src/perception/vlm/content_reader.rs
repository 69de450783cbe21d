//! The replay server's stand-in for a model that looks at the pixels: OCR an image's text
//! lines and answer as the floor-plan board whose place names they match best.

/// Answers an image by what is printed on it: OCR its text lines and pick the floor-plan
/// board whose place names they match best (a stand-in VLM that looks at the pixels).
pub struct ContentReader {
    ocr: crate::perception::ocr::OcrEngine,
    /// Each board's replay key and the place names printed on it.
    boards: Vec<(String, Vec<String>)>,
}

impl std::fmt::Debug for ContentReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ContentReader({} boards)", self.boards.len())
    }
}

/// A board is recognised when its names are matched this well on average...
const CONTENT_MATCH: f64 = 0.6;
/// ...and better than the next board by this much.
const CONTENT_MARGIN: f64 = 0.05;

impl ContentReader {
    pub fn new(ocr: crate::perception::ocr::OcrEngine, plan: &crate::floorplan::FloorPlan) -> Self {
        let boards = plan
            .signs
            .iter()
            .map(|s| {
                let names = s
                    .cues
                    .iter()
                    .filter(|c| c.label == crate::cue::Label::Text)
                    .map(|c| c.place.clone())
                    .collect();
                (s.replay_key(), names)
            })
            .filter(|(_, names): &(String, Vec<String>)| !names.is_empty())
            .collect();
        ContentReader { ocr, boards }
    }

    /// The replay key of the board `image` shows, if one is clearly it; otherwise what was
    /// read and why it names no board (the miss message carries it, for whoever debugs).
    pub(super) fn board_in(&mut self, image: &[u8]) -> Result<String, String> {
        let rgb = image::load_from_memory(image)
            .map_err(|e| format!("not an image: {e}"))?
            .to_rgb8();
        let lines: Vec<String> = self
            .ocr
            .read(&rgb)
            .map_err(|e| format!("OCR failed: {e}"))?
            .into_iter()
            .map(|l| {
                let (_, text) = crate::perception::ocr::split_arrows(&l.text);
                // Arrows the recogniser read as other symbols ("+", "中") lead the line.
                text.trim_matches(|c: char| !c.is_alphanumeric())
                    .to_string()
            })
            .filter(|t| t.chars().filter(|c| c.is_alphanumeric()).count() >= 2)
            .collect();
        if lines.is_empty() {
            return Err(format!(
                "no text read in the {}x{} image",
                rgb.width(),
                rgb.height()
            ));
        }
        // A soft F1 of lines read against names printed, each line and each name counting
        // by its best similarity: a board listing only some of the lines, or many more, or
        // names the lines only resemble, scores lower than the board the crop shows. Soft,
        // because OCR of a small crop misreads letters ("WARD5") that still tell boards apart.
        let best_similarity = |name: &str, among: &[String]| {
            among
                .iter()
                .map(|other| crate::cue::place_name_similarity(name, other))
                .fold(0.0, f64::max)
        };
        let mut scored: Vec<(f64, &String)> = self
            .boards
            .iter()
            .map(|(key, names)| {
                let p = lines.iter().map(|l| best_similarity(l, names)).sum::<f64>()
                    / lines.len() as f64;
                let r = names
                    .iter()
                    .map(|n| best_similarity(n, &lines))
                    .sum::<f64>()
                    / names.len() as f64;
                let f1 = if p + r > 0.0 {
                    2.0 * p * r / (p + r)
                } else {
                    0.0
                };
                (f1, key)
            })
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
        let Some(&(best, key)) = scored.first() else {
            return Err("the floor plan has no boards with place names".into());
        };
        // Boards that tie and print the same names are the same answer; a tie between
        // different ones is not a reading.
        let rival = scored[1..].iter().find(|(score, k)| {
            best - score < CONTENT_MARGIN && self.names_of(k) != self.names_of(key)
        });
        match rival {
            _ if best < CONTENT_MATCH => Err(format!(
                "read {lines:?}; the best board, {key}, matches only {best:.2}"
            )),
            Some((score, other)) => Err(format!(
                "read {lines:?}; boards {key} ({best:.2}) and {other} ({score:.2}) match alike"
            )),
            None => Ok(key.clone()),
        }
    }

    fn names_of(&self, key: &str) -> Option<&Vec<String>> {
        self.boards.iter().find(|(k, _)| k == key).map(|(_, n)| n)
    }
}
