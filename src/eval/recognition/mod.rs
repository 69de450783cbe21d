//! Sign recognition metrics, reproducing the original scoring rules of the paper's code
//! release on its data format, and the full-pipeline per-sign metrics.
//!
//! The rules, as the released numbers require them (each checked against the README's
//! reference values by the tests):
//!
//! 1. **Crops** are keyed `<image stem>_<annotation index>`; a ground-truth sign counts
//!    when it has any cue; `--exclude` lists crops (`<key>.jpg`) left out.
//! 2. **Normalisation**: place names uppercased with spaces removed; directions
//!    uppercased with spaces removed; a list of directions becomes a sorted tuple; a cue
//!    whose direction contains `DOWN` or `AND` is dropped together with its place.
//! 3. **`mixed`** ground truth (a place shown as text and symbol) is merged into both the
//!    text and the symbol ground truth (a later key replaces an earlier one in place).
//! 4. **Matching**, per sign and per kind: first exact matches (same normalised place,
//!    same direction); then greedy pairing of what is left by the best similarity,
//!    pairing while the best similarity is above 0, first pair in ground-truth then
//!    prediction order on ties; a pair counts as matched only if its directions are
//!    equal. Text similarity: none (exact mode), or char-set Jaccard times "the ground
//!    truth is a substring of the prediction" (substring mode). Symbol similarity:
//!    char-set Jaccard (`charset`) of the names.
//! 5. **Precision** = matched / predicted cues, **recall** = matched / ground-truth cues,
//!    micro-averaged over all signs, separately for text (exact, substring) and symbols.
//! 6. **Per-sign success** for text or symbols: every ground-truth cue of that kind
//!    matched (extra predictions allowed). **Overall** is the original's arithmetic: with
//!    T and S the text and symbol cues matched (mixed cues merged into both, rule 3), a
//!    sign succeeds when T and S are both complete, or when
//!    `S + T - common == |symbol gt| + |text gt| - |mixed|`, where `|mixed|` counts the
//!    raw `mixed` keys of the file (also those dropped by rule 2) and `common` the raw
//!    mixed keys matched both as text and as symbol, looked up in maps keyed by
//!    normalised names (so a key with a space or lower case never counts). The quirks
//!    are kept on purpose: a sign whose only mixed cue was dropped can succeed with a
//!    cue missed. `--strict` instead asks for every text cue matched by text, every
//!    symbol cue by symbols and every mixed cue by either.
//!
//! The full pipeline scores each released matched detection (IoU >= 0.5 with a readable
//! ground-truth sign) by the overall rule with substring text and (like the reference)
//! MiniLM symbol similarity where the model is fetched: precision over matched
//! detections, recall over all readable ground-truth signs of the evaluated images.
//! `eval calibrate` judges a "perfect reading" by the strict rule (every cue right).

mod input;
use input::{cue_map, raw_keys};

pub use input::{
    load_ground_truth, load_predictions, predicted_sign, GroundTruthSign, ItemProblem,
    PredictedSign,
};
use serde::Serialize;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// A normalised direction: one label, or a sorted tuple of labels.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(untagged)]
pub enum NormDirection {
    One(String),
    Many(Vec<String>),
}

/// Place -> direction, in insertion order (the original iterates Python dicts).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct CueMap(pub Vec<(String, NormDirection)>);

impl CueMap {
    fn insert(&mut self, key: String, dir: NormDirection) {
        match self.0.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = dir,
            None => self.0.push((key, dir)),
        }
    }
    fn merged(&self, other: &CueMap) -> CueMap {
        let mut out = self.clone();
        for (k, d) in &other.0 {
            out.insert(k.clone(), d.clone());
        }
        out
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    fn keys(&self) -> impl Iterator<Item = &String> {
        self.0.iter().map(|(k, _)| k)
    }
}

/// Char-set Jaccard similarity of two names (the original's text and charset measure).
pub(crate) fn charset_jaccard(a: &str, b: &str) -> f64 {
    let sa: BTreeSet<char> = a.chars().collect();
    let sb: BTreeSet<char> = b.chars().collect();
    let union = sa.union(&sb).count();
    if union == 0 {
        0.0
    } else {
        sa.intersection(&sb).count() as f64 / union as f64
    }
}

/// How leftover names are paired after exact matching.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Similarity {
    /// Exact matching only.
    None,
    /// Char-set Jaccard times "ground truth is a substring of the prediction".
    TextSubstring,
    /// Char-set Jaccard.
    Charset,
}

impl Similarity {
    fn score(self, gt: &str, pred: &str) -> f64 {
        match self {
            Similarity::None => 0.0,
            Similarity::TextSubstring => {
                if pred.contains(gt) {
                    charset_jaccard(gt, pred)
                } else {
                    0.0
                }
            }
            Similarity::Charset => charset_jaccard(gt, pred),
        }
    }
}

/// Ground-truth keys matched (rule 4).
pub fn match_cues(gt: &CueMap, pred: &CueMap, similarity: Similarity) -> BTreeSet<String> {
    if similarity == Similarity::None {
        return match_cues_with(gt, pred, None);
    }
    match_cues_with(
        gt,
        pred,
        Some(&mut |a: &str, b: &str| similarity.score(a, b)),
    )
}

/// A similarity of two normalised names.
pub type NameSimilarity<'a> = dyn FnMut(&str, &str) -> f64 + 'a;

/// Rule 4 with any similarity (`None`: exact matches only).
pub fn match_cues_with(
    gt: &CueMap,
    pred: &CueMap,
    mut similarity: Option<&mut NameSimilarity<'_>>,
) -> BTreeSet<String> {
    let mut left_gt: Vec<(String, NormDirection)> = Vec::new();
    let mut left_pred: Vec<(String, NormDirection)> = pred.0.clone();
    let mut matched = BTreeSet::new();
    for (k, d) in &gt.0 {
        match left_pred.iter().position(|(pk, pd)| pk == k && pd == d) {
            Some(i) => {
                left_pred.remove(i);
                matched.insert(k.clone());
            }
            None => left_gt.push((k.clone(), d.clone())),
        }
    }
    let Some(score) = similarity.as_mut() else {
        return matched;
    };
    while !left_gt.is_empty() && !left_pred.is_empty() {
        let mut best: Option<(f64, usize, usize)> = None;
        for (gi, (gk, _)) in left_gt.iter().enumerate() {
            for (pi, (pk, _)) in left_pred.iter().enumerate() {
                let s = score(gk, pk);
                if best.is_none_or(|(b, _, _)| s > b) {
                    best = Some((s, gi, pi));
                }
            }
        }
        let Some((s, gi, pi)) = best else { break };
        if s <= 0.0 {
            break;
        }
        let (gk, gd) = left_gt.remove(gi);
        let (_, pd) = left_pred.remove(pi);
        if gd == pd {
            matched.insert(gk);
        }
    }
    matched
}

/// Precision, recall and per-sign success of one kind of cue.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct KindScore {
    pub matched: usize,
    pub predicted: usize,
    pub ground_truth: usize,
    pub precision: f64,
    pub recall: f64,
    pub signs_succeeded: usize,
}

impl KindScore {
    fn finish(mut self) -> Self {
        self.precision = ratio(self.matched, self.predicted);
        self.recall = ratio(self.matched, self.ground_truth);
        self
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecognitionScores {
    pub rules: &'static str,
    pub symbol_similarity: &'static str,
    pub signs: usize,
    pub text_exact: KindScore,
    pub text_substring: KindScore,
    pub symbol: KindScore,
    pub overall_exact_signs: usize,
    pub overall_substring_signs: usize,
    pub problems: Vec<ItemProblem>,
}

/// Whether a sign is fully understood (rule 6, overall), by the original rule
/// ([`OverallRule::Original`]).
pub fn sign_understood(
    gt: &GroundTruthSign,
    pred: &PredictedSign,
    text_similarity: Similarity,
) -> bool {
    sign_understood_with(
        gt,
        pred,
        text_similarity,
        &mut |a: &str, b: &str| Similarity::Charset.score(a, b),
        OverallRule::Original,
    )
}

/// How per-sign overall success is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverallRule {
    /// The original's arithmetic (rule 6).
    Original,
    /// Every text cue matched by text, every symbol cue by symbols, every mixed cue by
    /// either.
    Strict,
}

/// [`sign_understood`] with another symbol similarity and rule.
pub fn sign_understood_with(
    gt: &GroundTruthSign,
    pred: &PredictedSign,
    text_similarity: Similarity,
    symbol: &mut dyn FnMut(&str, &str) -> f64,
    rule: OverallRule,
) -> bool {
    let text_gt = gt.text.merged(&gt.mixed);
    let symbol_gt = gt.symbol.merged(&gt.mixed);
    let tm = match_cues(&text_gt, &pred.text, text_similarity);
    let sm = match_cues_with(&symbol_gt, &pred.symbol, Some(symbol));
    match rule {
        OverallRule::Strict => {
            gt.text.keys().all(|k| tm.contains(k))
                && gt.symbol.keys().all(|k| sm.contains(k))
                && gt.mixed.keys().all(|k| tm.contains(k) || sm.contains(k))
        }
        OverallRule::Original => {
            let (t, s) = (tm.len() as i64, sm.len() as i64);
            let (t_gt, s_gt) = (text_gt.len() as i64, symbol_gt.len() as i64);
            if t == t_gt && s == s_gt {
                return true;
            }
            // Mixed cues read right both as text and as symbol, counted once: looked up
            // by their raw keys in maps keyed by normalised names.
            let common = gt
                .mixed_raw_keys
                .iter()
                .filter(|k| tm.contains(*k) && sm.contains(*k))
                .count() as i64;
            s + t - common == s_gt + t_gt - gt.mixed_raw_keys.len() as i64
        }
    }
}

/// Scores predictions against ground truth (rules 1-6). In strict mode mixed cues are
/// scored once (in the text rows when read as text, else in the symbol rows), and
/// floor-pointing directions are compared as read instead of dropped.
pub fn score_recognition(
    gt: &BTreeMap<String, (GroundTruthSign, Value)>,
    pred: &BTreeMap<String, PredictedSign>,
    exclude: &BTreeSet<String>,
    strict: bool,
    problems: Vec<ItemProblem>,
) -> RecognitionScores {
    score_recognition_with(
        gt,
        pred,
        exclude,
        strict,
        problems,
        "charset",
        &mut |a: &str, b: &str| Similarity::Charset.score(a, b),
    )
}

/// [`score_recognition`] with another symbol similarity, named in the output.
pub fn score_recognition_with(
    gt: &BTreeMap<String, (GroundTruthSign, Value)>,
    pred: &BTreeMap<String, PredictedSign>,
    exclude: &BTreeSet<String>,
    strict: bool,
    mut problems: Vec<ItemProblem>,
    symbol_similarity: &'static str,
    symbol: &mut dyn FnMut(&str, &str) -> f64,
) -> RecognitionScores {
    let (mut te, mut ts, mut sy) = (
        KindScore::default(),
        KindScore::default(),
        KindScore::default(),
    );
    let (mut overall_e, mut overall_s, mut signs) = (0, 0, 0);
    let empty = PredictedSign::default();
    for key in pred
        .keys()
        .filter(|k| !gt.contains_key(*k) && !exclude.contains(*k))
    {
        problems.push(ItemProblem {
            item: key.clone(),
            problem: "prediction for a crop without ground truth".into(),
        });
    }
    for (key, (g, _)) in gt.iter().filter(|(k, _)| !exclude.contains(*k)) {
        signs += 1;
        let p = pred.get(key).unwrap_or_else(|| {
            problems.push(ItemProblem {
                item: key.clone(),
                problem: "no prediction for this crop (scored as empty)".into(),
            });
            &empty
        });
        let (text_gt, symbol_gt) = if strict {
            // Each mixed cue once: where the parser put it, else with the symbols.
            let mut t = g.text.clone();
            let mut s = g.symbol.clone();
            for (k, d) in &g.mixed.0 {
                if p.text.keys().any(|x| x == k) {
                    t.insert(k.clone(), d.clone());
                } else {
                    s.insert(k.clone(), d.clone());
                }
            }
            (t, s)
        } else {
            (g.text.merged(&g.mixed), g.symbol.merged(&g.mixed))
        };
        for (score, gt_map, pred_map, sim) in [
            (&mut te, &text_gt, &p.text, Some(Similarity::None)),
            (&mut ts, &text_gt, &p.text, Some(Similarity::TextSubstring)),
            (&mut sy, &symbol_gt, &p.symbol, None),
        ] {
            let m = match sim {
                Some(sim) => match_cues(gt_map, pred_map, sim),
                None => match_cues_with(gt_map, pred_map, Some(&mut *symbol)),
            };
            score.matched += m.len();
            score.predicted += pred_map.len();
            score.ground_truth += gt_map.len();
            if m.len() == gt_map.len() {
                score.signs_succeeded += 1;
            }
        }
        let rule = if strict {
            OverallRule::Strict
        } else {
            OverallRule::Original
        };
        overall_e += usize::from(sign_understood_with(
            g,
            p,
            Similarity::None,
            &mut *symbol,
            rule,
        ));
        overall_s += usize::from(sign_understood_with(
            g,
            p,
            Similarity::TextSubstring,
            &mut *symbol,
            rule,
        ));
    }
    RecognitionScores {
        rules: if strict { "strict" } else { "original" },
        symbol_similarity,
        signs,
        text_exact: te.finish(),
        text_substring: ts.finish(),
        symbol: sy.finish(),
        overall_exact_signs: overall_e,
        overall_substring_signs: overall_s,
        problems,
    }
}

/// Full pipeline per-sign precision and recall.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FullPipelineScores {
    pub understood: usize,
    pub matched_detections: usize,
    pub readable_ground_truth_signs: usize,
    pub precision: f64,
    pub recall: f64,
    pub problems: Vec<ItemProblem>,
}

pub fn score_full_pipeline(
    matched: &Value,
    gt: &Value,
    exclude_images: &BTreeSet<String>,
    min_iou: f64,
    strict: bool,
) -> FullPipelineScores {
    score_full_pipeline_with(
        matched,
        gt,
        exclude_images,
        min_iou,
        strict,
        &mut |a: &str, b: &str| Similarity::Charset.score(a, b),
    )
}

/// [`score_full_pipeline`] with another symbol similarity.
pub fn score_full_pipeline_with(
    matched: &Value,
    gt: &Value,
    exclude_images: &BTreeSet<String>,
    min_iou: f64,
    strict: bool,
    symbol: &mut dyn FnMut(&str, &str) -> f64,
) -> FullPipelineScores {
    let mut problems = Vec::new();
    let gt_signs = load_ground_truth(gt, strict, &mut problems);
    let readable = gt_signs
        .keys()
        .filter(|k| {
            !exclude_images
                .iter()
                .any(|img| k.starts_with(&format!("{img}_")))
        })
        .count();
    let mut understood = 0;
    let mut detections = 0;
    for (i, e) in matched.as_array().into_iter().flatten().enumerate() {
        let path = e.get("frame_path").and_then(Value::as_str).unwrap_or("");
        let base = path.rsplit('/').next().unwrap_or(path);
        let stem = base.rsplit_once('.').map_or(base, |(s, _)| s);
        if exclude_images.contains(stem) {
            continue;
        }
        let item = format!("detection #{i} ({base})");
        let iou = e.get("iou").and_then(Value::as_f64).unwrap_or(0.0);
        let Some(gt_response) = e.get("gt response") else {
            problems.push(ItemProblem {
                item,
                problem: "missing gt response".into(),
            });
            continue;
        };
        let mut local = Vec::new();
        let g = GroundTruthSign {
            text: cue_map(gt_response.get("text labels"), strict, &item, &mut local),
            symbol: cue_map(gt_response.get("symbol labels"), strict, &item, &mut local),
            mixed: cue_map(gt_response.get("mixed"), strict, &item, &mut local),
            mixed_raw_keys: raw_keys(gt_response.get("mixed")),
        };
        problems.extend(local);
        let readable_gt = ["text labels", "symbol labels", "mixed"].iter().any(|f| {
            gt_response
                .get(*f)
                .and_then(Value::as_object)
                .is_some_and(|o| !o.is_empty())
        });
        if !readable_gt || iou < min_iou {
            continue;
        }
        detections += 1;
        let Some(p) = e
            .get("voted response")
            .and_then(|v| predicted_sign(v, strict, &item, &mut problems))
        else {
            continue;
        };
        let rule = if strict {
            OverallRule::Strict
        } else {
            OverallRule::Original
        };
        understood += usize::from(sign_understood_with(
            &g,
            &p,
            Similarity::TextSubstring,
            &mut *symbol,
            rule,
        ));
    }
    FullPipelineScores {
        understood,
        matched_detections: detections,
        readable_ground_truth_signs: readable,
        precision: ratio(understood, detections),
        recall: ratio(understood, readable),
        problems,
    }
}

impl std::fmt::Display for RecognitionScores {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sim = if self.symbol_similarity == "minilm" {
            "all-MiniLM-L6-v2 cosine"
        } else {
            "char-set Jaccard"
        };
        writeln!(
            f,
            "sign recognition, {} signs ({} rules; symbol similarity: {sim})",
            self.signs, self.rules
        )?;
        writeln!(
            f,
            "{:<12} {:>12} {:>12} {:>10}",
            "", "text exact", "text substr", "symbol"
        )?;
        writeln!(
            f,
            "{:<12} {:>12.4} {:>12.4} {:>10.4}",
            "precision",
            self.text_exact.precision,
            self.text_substring.precision,
            self.symbol.precision
        )?;
        writeln!(
            f,
            "{:<12} {:>12.4} {:>12.4} {:>10.4}",
            "recall", self.text_exact.recall, self.text_substring.recall, self.symbol.recall
        )?;
        let pct = |n: usize| format!("{n}/{} ({:.1}%)", self.signs, 100.0 * ratio(n, self.signs));
        writeln!(
            f,
            "{:<12} {:>12} {:>12} {:>10}",
            "signs",
            self.text_exact.signs_succeeded,
            self.text_substring.signs_succeeded,
            self.symbol.signs_succeeded
        )?;
        writeln!(
            f,
            "overall per-sign success: exact {}, substring {}",
            pct(self.overall_exact_signs),
            pct(self.overall_substring_signs)
        )?;
        if !self.problems.is_empty() {
            writeln!(
                f,
                "{} input problems (see --json for the list)",
                self.problems.len()
            )?;
        }
        Ok(())
    }
}
