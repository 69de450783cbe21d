//! Many views of one board, fused: a robot sees a tracked board in several frames as it
//! drives up to it, and one frame's blur or angle spoils a line that the next frame
//! reads right. Each line of the board is found in every view by its place on the board
//! (its box centre as a share of the crop's height) and its spelling (near-identical
//! texts are one line misread), and its text and direction are voted on, each view's vote
//! weighted by its confidence and by the crop's width (a wider crop has more pixels a
//! letter, and reads better: docs/real_signs.md).
//!
//! Why not pick the best single view: on real crops the errors are per line (one frame
//! doubles "Rooms 2-203 to 2-276" with motion blur, the next misreads the other line), so
//! the best frame is still wrong somewhere while the vote is not.

use super::sign_reader::{ReadCue, SignReadout};
use crate::cue::{normalize_place_name, Directions};

/// Views kept per board; the oldest is dropped beyond this (a board tracked for minutes
/// must not grow without bound).
pub const MAX_VIEWS: usize = 8;

/// Two readings are one line when their box centres lie within this share of the crop's
/// height and their texts are this alike (normalised Levenshtein).
const SAME_ROW_SHARE: f32 = 0.12;
const SAME_TEXT_SIMILARITY: f64 = 0.7;

/// A line must gather this share of the views' total weight to be kept: a misreading of
/// a line in one view of five is outvoted, a line missed by one view of five is not lost.
const KEEP_SHARE: f32 = 0.35;

/// One view: its cues, and the crop's size in pixels.
#[derive(Clone, Debug)]
struct View {
    cues: Vec<ReadCue>,
    width_px: u32,
    height_px: u32,
}

/// The views of one tracked board, fused on demand.
#[derive(Clone, Debug)]
pub struct ViewFusion {
    views: std::collections::VecDeque<View>,
    /// The most views kept (1..=[`MAX_VIEWS`]); the oldest is dropped beyond it.
    max_views: usize,
}

impl Default for ViewFusion {
    fn default() -> Self {
        ViewFusion::with_max_views(MAX_VIEWS)
    }
}

/// A line being voted on: every view's reading of it, with its weight, and the views
/// (by index) that read it.
struct Line {
    row: f32,
    readings: Vec<(ReadCue, f32)>,
    views: std::collections::BTreeSet<usize>,
}

impl ViewFusion {
    pub fn new() -> ViewFusion {
        ViewFusion::default()
    }

    /// A fusion that keeps the newest `max_views` views (clamped to 1..=[`MAX_VIEWS`]).
    pub fn with_max_views(max_views: usize) -> ViewFusion {
        ViewFusion {
            views: std::collections::VecDeque::new(),
            max_views: max_views.clamp(1, MAX_VIEWS),
        }
    }

    /// Adds one view: the readout of a crop `width_px` x `height_px`.
    pub fn add(&mut self, readout: &SignReadout, width_px: u32, height_px: u32) {
        if self.views.len() >= self.max_views {
            self.views.pop_front();
        }
        self.views.push_back(View {
            cues: readout.cues.clone(),
            width_px: width_px.max(1),
            height_px: height_px.max(1),
        });
    }

    pub fn len(&self) -> usize {
        self.views.len()
    }

    pub fn is_empty(&self) -> bool {
        self.views.is_empty()
    }

    /// The board as the views agree on it, lines top to bottom; each kept line takes the
    /// spelling and the direction with the most weight among the views that read it.
    pub fn fused(&self) -> Vec<ReadCue> {
        let view_weight = |v: &View| v.width_px as f32;
        let total: f32 = self.views.iter().map(view_weight).sum();
        let mut lines: Vec<Line> = Vec::new();
        for (v, view) in self.views.iter().enumerate() {
            let w = view_weight(view);
            for cue in &view.cues {
                let row = (cue.box_px[1] + cue.box_px[3]) / 2.0 / view.height_px as f32;
                let key = normalize_place_name(&cue.cue.place);
                let weight = w * cue.confidence.clamp(0.05, 1.0);
                let same = lines.iter_mut().find(|l| {
                    (l.row - row).abs() <= SAME_ROW_SHARE
                        && l.readings.iter().any(|(r, _)| {
                            strsim::normalized_levenshtein(
                                &normalize_place_name(&r.cue.place),
                                &key,
                            ) >= SAME_TEXT_SIMILARITY
                        })
                });
                match same {
                    Some(line) => {
                        line.readings.push((cue.clone(), weight));
                        line.views.insert(v);
                    }
                    None => lines.push(Line {
                        row,
                        readings: vec![(cue.clone(), weight)],
                        views: [v].into_iter().collect(),
                    }),
                }
            }
        }
        let mut out: Vec<(f32, ReadCue)> = Vec::new();
        for line in lines {
            // A line's support is the weight of the views that read it, each once.
            let support: f32 = line
                .views
                .iter()
                .map(|&v| view_weight(&self.views[v]))
                .sum();
            if total > 0.0 && support < KEEP_SHARE * total && self.views.len() > 1 {
                continue;
            }
            let text = vote(
                line.readings
                    .iter()
                    .map(|(c, w)| (normalize_place_name(&c.cue.place), *w)),
            );
            let dir = vote(
                line.readings
                    .iter()
                    .map(|(c, w)| (direction_key(&c.cue.dir), *w)),
            );
            let (Some(text), Some(dir)) = (text, dir) else {
                continue;
            };
            // The reading that carries both winners (or the winning text) speaks for the line.
            let best = line
                .readings
                .iter()
                .filter(|(c, _)| normalize_place_name(&c.cue.place) == text)
                .max_by(|a, b| {
                    let both = |c: &ReadCue| direction_key(&c.cue.dir) == dir;
                    both(&a.0).cmp(&both(&b.0)).then(a.1.total_cmp(&b.1))
                });
            let Some((cue, _)) = best else {
                continue;
            };
            let mut cue = cue.clone();
            if direction_key(&cue.cue.dir) != dir {
                if let Some((other, _)) = line
                    .readings
                    .iter()
                    .find(|(c, _)| direction_key(&c.cue.dir) == dir)
                {
                    cue.cue.dir = other.cue.dir.clone();
                    cue.arrow_boxes_px = other.arrow_boxes_px.clone();
                }
            }
            out.push((line.row, cue));
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.into_iter().map(|(_, c)| c).collect()
    }
}

fn direction_key(d: &Directions) -> String {
    let mut labels: Vec<&str> = d.iter().map(|d| d.label()).collect();
    labels.sort_unstable();
    labels.join("+")
}

/// The key with the most weight (ties: the first met).
fn vote(items: impl Iterator<Item = (String, f32)>) -> Option<String> {
    let mut tally: Vec<(String, f32)> = Vec::new();
    for (k, w) in items {
        match tally.iter_mut().find(|(t, _)| *t == k) {
            Some(slot) => slot.1 += w,
            None => tally.push((k, w)),
        }
    }
    tally
        .into_iter()
        .fold(None, |best: Option<(String, f32)>, (k, w)| match best {
            Some((bk, bw)) if bw >= w => Some((bk, bw)),
            _ => Some((k, w)),
        })
        .map(|(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::{Cue, Direction};

    fn cue(place: &str, dir: Direction, row_px: f32, confidence: f32) -> ReadCue {
        ReadCue {
            cue: Cue::text(place, dir),
            confidence,
            box_px: [10.0, row_px - 5.0, 90.0, row_px + 5.0],
            arrow_boxes_px: Vec::new(),
        }
    }

    fn readout(cues: Vec<ReadCue>) -> SignReadout {
        SignReadout {
            cues,
            ..SignReadout::default()
        }
    }

    /// Three views of a two-line board, each wrong somewhere (a doubled letter, a line
    /// missed, an arrow misread): the fused board has both lines right.
    #[test]
    fn views_wrong_in_different_lines_fuse_into_the_right_board() {
        let mut f = ViewFusion::new();
        f.add(
            &readout(vec![
                cue("Ro9ms 2-203 to 2-276", Direction::Straight, 20.0, 0.6),
                cue("Rooms 2-101 to 2-129", Direction::Straight, 45.0, 0.8),
            ]),
            300,
            100,
        );
        f.add(
            &readout(vec![cue(
                "Rooms 2-203 to 2-276",
                Direction::Straight,
                21.0,
                0.8,
            )]),
            320,
            104,
        );
        f.add(
            &readout(vec![
                cue("Rooms 2-203 to 2-276", Direction::Straight, 22.0, 0.8),
                cue("Rooms 2-101 to 2-129", Direction::Locational, 47.0, 0.5),
            ]),
            340,
            110,
        );
        let fused = f.fused();
        let got: Vec<(String, Vec<Direction>)> = fused
            .iter()
            .map(|c| (c.cue.place.clone(), c.cue.dir.iter().collect()))
            .collect();
        assert_eq!(
            got,
            vec![
                (
                    "Rooms 2-203 to 2-276".to_string(),
                    vec![Direction::Straight]
                ),
                (
                    "Rooms 2-101 to 2-129".to_string(),
                    vec![Direction::Straight]
                ),
            ]
        );
    }

    /// A line one view of several made up is outvoted; the views kept are bounded.
    #[test]
    fn a_line_one_view_made_up_is_dropped_and_views_are_bounded() {
        let mut f = ViewFusion::new();
        for i in 0..(MAX_VIEWS + 3) {
            let mut cues = vec![cue("Stairs", Direction::Left, 30.0, 0.9)];
            if i == MAX_VIEWS + 1 {
                cues.push(cue("Person", Direction::Locational, 80.0, 0.9));
            }
            f.add(&readout(cues), 200, 100);
        }
        assert_eq!(f.len(), MAX_VIEWS);
        let fused = f.fused();
        assert_eq!(fused.len(), 1, "{fused:?}");
        assert_eq!(fused[0].cue.place, "Stairs");
    }
}
