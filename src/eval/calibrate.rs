//! Estimating the simulator's `noisy` perception model from a real parser's answers.
//!
//! Per sign and kind (text: text labels and mixed; symbols: symbol labels and mixed), the
//! parser's cues are paired with the ground truth: first by identical names, then
//! greedily by char-set Jaccard of the names (at least [`MIN_NAME_SIMILARITY`]). A paired
//! cue whose name differs is a corrupted name; a pair whose directions differ is a wrong
//! direction (and feeds the confusion matrix); an unpaired ground-truth cue was dropped;
//! an unpaired prediction was invented. Errors cluster on hard boards, so the share of
//! signs read fully right is estimated on its own and the per-cue rates on the others.

use super::recognition::{
    charset_jaccard, load_ground_truth, load_predictions, sign_understood_with, CueMap,
    ItemProblem, NormDirection, OverallRule, Similarity,
};
use crate::cue::Direction;
use crate::sim::noisy_perception::{CueErrorRates, NoiseRates};
use serde::Serialize;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// Names this similar (char-set Jaccard) or more can be the same place misread.
pub const MIN_NAME_SIMILARITY: f64 = 0.5;

#[derive(Clone, Debug, Default, Serialize)]
pub struct KindCounts {
    pub ground_truth: usize,
    pub predicted: usize,
    pub paired: usize,
    pub corrupted_names: usize,
    pub wrong_directions: usize,
    pub dropped: usize,
    pub invented: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    pub signs: usize,
    /// Signs every cue of which was read right (exact text, char-set symbols).
    pub perfect_signs: usize,
    pub text: KindCounts,
    pub symbol: KindCounts,
    pub model: NoiseRates,
    pub problems: Vec<ItemProblem>,
}

fn first_direction(d: &NormDirection) -> Option<Direction> {
    let label = match d {
        NormDirection::One(s) => s.clone(),
        NormDirection::Many(v) => v.first()?.clone(),
    };
    Direction::parse(&label).ok()
}

fn pair(
    gt: &CueMap,
    pred: &CueMap,
    counts: &mut KindCounts,
    confusion: &mut BTreeMap<Direction, BTreeMap<Direction, usize>>,
) {
    counts.ground_truth += gt.len();
    counts.predicted += pred.len();
    let mut left_pred: Vec<&(String, NormDirection)> = pred.0.iter().collect();
    let mut left_gt = Vec::new();
    let mut pairs: Vec<(&NormDirection, &NormDirection, bool)> = Vec::new();
    for g in &gt.0 {
        match left_pred.iter().position(|p| p.0 == g.0) {
            Some(i) => {
                let p = left_pred.remove(i);
                pairs.push((&g.1, &p.1, false));
            }
            None => left_gt.push(g),
        }
    }
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for (gi, g) in left_gt.iter().enumerate() {
            for (pi, p) in left_pred.iter().enumerate() {
                let s = charset_jaccard(&g.0, &p.0);
                if s >= MIN_NAME_SIMILARITY && best.is_none_or(|(b, _, _)| s > b) {
                    best = Some((s, gi, pi));
                }
            }
        }
        let Some((_, gi, pi)) = best else { break };
        let g = left_gt.remove(gi);
        let p = left_pred.remove(pi);
        pairs.push((&g.1, &p.1, true));
    }
    counts.dropped += left_gt.len();
    counts.invented += left_pred.len();
    for (g, p, corrupted) in pairs {
        counts.paired += 1;
        counts.corrupted_names += usize::from(corrupted);
        if g != p {
            counts.wrong_directions += 1;
            if let (Some(a), Some(b)) = (first_direction(g), first_direction(p)) {
                if a != b {
                    *confusion.entry(a).or_default().entry(b).or_insert(0) += 1;
                }
            }
        }
    }
}

fn rate(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        ((a as f64 / b as f64) * 10_000.0).round() / 10_000.0
    }
}

fn rates(c: &KindCounts) -> CueErrorRates {
    CueErrorRates {
        drop_rate: rate(c.dropped, c.ground_truth),
        wrong_direction_rate: rate(c.wrong_directions, c.paired),
        name_corruption_rate: rate(c.corrupted_names, c.paired),
    }
}

/// Calibrates a noise model from ground truth and predictions (released or signnav format).
pub fn calibrate(
    gt_json: &Value,
    pred_json: &Value,
    exclude: &BTreeSet<String>,
    source: &str,
) -> Calibration {
    let mut problems = Vec::new();
    let gt = load_ground_truth(gt_json, false, &mut problems);
    let pred = load_predictions(pred_json, false, &mut problems);
    let (mut text, mut symbol) = (KindCounts::default(), KindCounts::default());
    let mut confusion: BTreeMap<Direction, BTreeMap<Direction, usize>> = BTreeMap::new();
    let mut signs = 0;
    let mut perfect_signs = 0;
    let mut invented_on_perfect = 0;
    let empty = Default::default();
    for (key, (g, _)) in gt.iter().filter(|(k, _)| !exclude.contains(*k)) {
        signs += 1;
        let p = pred.get(key).unwrap_or(&empty);
        // Every cue right (the strict overall rule): the original's arithmetic can count a
        // sign with a missed cue as understood.
        if sign_understood_with(
            g,
            p,
            Similarity::None,
            &mut |a: &str, b: &str| charset_jaccard(a, b),
            OverallRule::Strict,
        ) {
            // Fully right: counts towards the perfect share; its extra cues still count
            // as invented, the rest of its cues do not dilute the error rates.
            perfect_signs += 1;
            let (mut t, mut s) = (KindCounts::default(), KindCounts::default());
            let mut scratch = BTreeMap::new();
            let mut tg = g.text.clone();
            let mut sg = g.symbol.clone();
            for (k, d) in &g.mixed.0 {
                tg.0.push((k.clone(), d.clone()));
                sg.0.push((k.clone(), d.clone()));
            }
            pair(&tg, &p.text, &mut t, &mut scratch);
            pair(&sg, &p.symbol, &mut s, &mut scratch);
            invented_on_perfect += t.invented + s.invented;
            continue;
        }
        let mut text_gt = g.text.clone();
        let mut symbol_gt = g.symbol.clone();
        for (k, d) in &g.mixed.0 {
            text_gt.0.push((k.clone(), d.clone()));
            symbol_gt.0.push((k.clone(), d.clone()));
        }
        pair(&text_gt, &p.text, &mut text, &mut confusion);
        pair(&symbol_gt, &p.symbol, &mut symbol, &mut confusion);
    }
    // Up to two invented cues per sign: each slot's chance is half the mean count, capped.
    let invented_per_sign =
        (text.invented + symbol.invented + invented_on_perfect) as f64 / signs.max(1) as f64;
    let confusion_rows = confusion
        .into_iter()
        .map(|(from, row)| {
            let total: usize = row.values().sum();
            (
                from,
                row.into_iter()
                    .map(|(to, n)| (to, rate(n, total)))
                    .collect(),
            )
        })
        .collect();
    let model = NoiseRates {
        perfect_reading_rate: rate(perfect_signs, signs),
        text: rates(&text),
        symbol: rates(&symbol),
        hallucination_rate: ((invented_per_sign / 2.0).min(0.95) * 10_000.0).round() / 10_000.0,
        direction_confusion: confusion_rows,
        source: Some(source.to_string()),
        ..NoiseRates::uncalibrated()
    };
    Calibration {
        signs,
        perfect_signs,
        text,
        symbol,
        model,
        problems,
    }
}
