//! `signnav eval`: the paper's metrics on the released data format.

use crate::cli::stdout::{out, outln};

use super::{BadInput, Outcome};
use clap::{Subcommand, ValueEnum};
use signnav::eval::recognition::{
    load_ground_truth, load_predictions, score_full_pipeline, score_recognition,
    score_recognition_with,
};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SymbolSimilarity {
    /// MiniLM when its model files are in the cache, else char-set Jaccard (said in the output).
    Auto,
    /// Char-set Jaccard of the names.
    Charset,
    /// all-MiniLM-L6-v2 sentence embeddings (`bash scripts/fetch_models.sh` first).
    Minilm,
}

#[derive(Subcommand, Debug)]
pub enum EvalCommand {
    /// Cue precision, recall and per-sign success on sign crops.
    Recognition {
        /// Ground truth: the released annotations (e.g. `fixtures/sign-understanding/gt_annotation.json`).
        #[arg(long)]
        gt: PathBuf,
        /// Predictions: one parser answer per crop, in the released predictions' format.
        #[arg(long)]
        pred: PathBuf,
        /// Crops to leave out, one `<key>.jpg` per line.
        #[arg(long)]
        exclude: Option<PathBuf>,
        /// How symbol names are compared: MiniLM embeddings where the model is fetched (auto), or char-set Jaccard.
        #[arg(long, value_enum, default_value_t = SymbolSimilarity::Auto)]
        symbol_sim: SymbolSimilarity,
        /// The corrected rules instead of the original ones.
        #[arg(long)]
        strict: bool,
        /// Both the original and the corrected rules.
        #[arg(long, conflicts_with = "strict")]
        both: bool,
        /// Print the scores as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Per-cue scores by crop width: text right, text and direction right.
    Cues {
        /// Ground truth: annotations in the paper's format (e.g. a real set's `gt_annotation.json`).
        #[arg(long)]
        gt: PathBuf,
        /// Predictions: `signnav read --json` output, or the released predictions' format.
        #[arg(long)]
        pred: PathBuf,
        /// The folder of the crops (their widths bin the cues).
        #[arg(long)]
        images: PathBuf,
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
    },
    /// COCO-style AP and AR of sign detections (as pycocotools computes them).
    Detection {
        /// Ground-truth boxes (the released detection annotations).
        #[arg(long)]
        gt: PathBuf,
        /// Detections: `[{"image": "<file name>", "bbox": [...], "score": s}]`.
        #[arg(long)]
        pred: PathBuf,
        /// Box layout of the detections; required, never guessed.
        #[arg(long, value_enum)]
        box_format: signnav::eval::detection::BoxFormat,
        /// Box layout of the ground truth (the released file uses cxcywh).
        #[arg(long, value_enum, default_value = "cxcywh")]
        gt_box_format: signnav::eval::detection::BoxFormat,
        /// Print the scores as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Estimate the simulator's noisy perception model from a parser's answers.
    Calibrate {
        /// Ground truth: the released annotations.
        #[arg(long)]
        gt: PathBuf,
        /// The parser's answers to calibrate on, in the released predictions' format.
        #[arg(long)]
        pred: PathBuf,
        /// Crops to leave out, one `<key>.jpg` per line.
        #[arg(long)]
        exclude: Option<PathBuf>,
        /// Write the model: `mission --perception noisy --perception-model FILE` reads with it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Names the source in the model file.
        #[arg(long, default_value = "released predictions")]
        source: String,
    },
    /// Per-sign precision and recall of detection + parsing, from matched detections.
    FullPipeline {
        /// Ground truth: the released annotations.
        #[arg(long)]
        gt: PathBuf,
        /// Detections matched to ground-truth boxes, with the parser's answer for each (the released full-pipeline format).
        #[arg(long)]
        matched: PathBuf,
        /// Whole images to leave out, one file name per line.
        #[arg(long)]
        exclude: Option<PathBuf>,
        /// Smallest IoU at which a detection counts as the ground-truth board.
        #[arg(long, default_value_t = 0.5, value_parser = super::shared_args::share)]
        min_iou: f64,
        /// The corrected rules instead of the original ones.
        #[arg(long)]
        strict: bool,
        /// Symbol name similarity: MiniLM embeddings where the model is fetched (auto),
        /// or char-set Jaccard.
        #[arg(long, value_enum, default_value_t = SymbolSimilarity::Auto)]
        symbol_sim: SymbolSimilarity,
        /// Print the scores as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// MiniLM's similarity of two symbol names, counted on `bar` (it runs once per symbol
/// pair: the long part of a scoring); a failed embedding scores 0 and is kept in `errors`.
fn counted_similarity<'a>(
    embedder: &'a mut signnav::eval::embedding::SentenceEmbedder,
    bar: &'a indicatif::ProgressBar,
    errors: &'a mut Vec<String>,
) -> impl FnMut(&str, &str) -> f64 + 'a {
    move |a, b| {
        bar.inc(1);
        embedder
            .similarity(&format!("symbol of {a}"), &format!("symbol of {b}"))
            .unwrap_or_else(|e| {
                errors.push(e.to_string());
                0.0
            })
    }
}

/// The MiniLM embedder `--symbol-sim` asks for: required (`minilm`), where available
/// (`auto`, saying so when it falls back to char-set Jaccard), or none (`charset`).
fn symbol_embedder(
    symbol_sim: SymbolSimilarity,
) -> Result<Option<signnav::eval::embedding::SentenceEmbedder>, BadInput> {
    let load = signnav::eval::embedding::SentenceEmbedder::load_from_models_dir;
    Ok(match symbol_sim {
        SymbolSimilarity::Minilm => Some(load().map_err(|e| {
            BadInput(format!(
                "--symbol-sim minilm: {e}; or use --symbol-sim charset"
            ))
        })?),
        SymbolSimilarity::Auto => match load() {
            Ok(e) => Some(e),
            Err(e) => {
                eprintln!("note: symbol similarity falls back to char-set Jaccard ({e})");
                None
            }
        },
        SymbolSimilarity::Charset => None,
    })
}

fn read_json(path: &Path) -> anyhow::Result<serde_json::Value> {
    let text = signnav::input_file::read_to_string(path, signnav::input_file::MAX_TEXT_FILE_BYTES)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
    Ok(serde_json::from_str(&text)
        .map_err(|e| BadInput(format!("{} is not JSON: {e}", path.display())))?)
}

fn read_list(path: &Option<PathBuf>) -> anyhow::Result<BTreeSet<String>> {
    let Some(path) = path else {
        return Ok(BTreeSet::new());
    };
    let text = signnav::input_file::read_to_string(path, signnav::input_file::MAX_TEXT_FILE_BYTES)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| l.rsplit_once('.').map_or(l, |(s, _)| s).to_string())
        .collect())
}

/// Refuses inputs that leave nothing to score: no ground-truth sign, or no prediction
/// at all (swapped or empty files); 0/0 is no score. Predictions for none of the
/// ground-truth signs are scored (every sign unanswered) with a warning.
fn require_overlap<G, P>(
    gt: &std::collections::BTreeMap<String, G>,
    pred: &std::collections::BTreeMap<String, P>,
    pred_path: &Path,
    problems: usize,
) -> Result<(), BadInput> {
    if gt.is_empty() || pred.is_empty() {
        return Err(BadInput(format!(
            "nothing to score: {} ground-truth signs and {} predictions in {} ({problems} \
             input problems); are the files swapped or empty? Nothing was written.",
            gt.len(),
            pred.len(),
            pred_path.display()
        )));
    }
    if !gt.keys().any(|k| pred.contains_key(k)) {
        eprintln!(
            "warning: no prediction in {} is for a ground-truth sign: every sign counts as \
             unanswered (files from different datasets?)",
            pred_path.display()
        );
    }
    Ok(())
}

pub fn run(cmd: EvalCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match cmd {
        EvalCommand::Recognition {
            gt,
            pred,
            exclude,
            symbol_sim,
            strict,
            both,
            json,
        } => {
            let mut embedder = symbol_embedder(symbol_sim)?;
            let gt_json = read_json(&gt)?;
            let pred_json = read_json(&pred)?;
            let excluded = read_list(&exclude)?;
            if exclude.is_none() {
                eprintln!(
                    "note: no --exclude, so every annotated crop is scored; the paper leaves \
                     some out (162 signs of the released set): add --exclude \
                     fixtures/sign-understanding/recognition-exclude-imgs.txt"
                );
            }
            let modes: Vec<bool> = if both {
                vec![false, true]
            } else {
                vec![strict]
            };
            let mut all = Vec::new();
            for strict in modes {
                let mut problems = Vec::new();
                let g = load_ground_truth(&gt_json, strict, &mut problems);
                let p = load_predictions(&pred_json, strict, &mut problems);
                require_overlap(&g, &p, &pred, problems.len())?;
                let mut embedding_errors: Vec<String> = Vec::new();
                let scores = match embedder.as_mut() {
                    Some(e) => {
                        let bar = super::spinner("scoring", "symbol comparisons", quiet);
                        let mut sim = counted_similarity(e, &bar, &mut embedding_errors);
                        let scores = score_recognition_with(
                            &g, &p, &excluded, strict, problems, "minilm", &mut sim,
                        );
                        bar.finish_and_clear();
                        scores
                    }
                    None => score_recognition(&g, &p, &excluded, strict, problems),
                };
                if let Some(first) = embedding_errors.first() {
                    return Err(anyhow::anyhow!(
                        "embedding failed ({} times): {first}",
                        embedding_errors.len()
                    ));
                }

                if !json {
                    out!("{scores}")?;
                }
                all.push(scores);
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&all)?)?;
            }
            Ok(Outcome::Success)
        }
        EvalCommand::Cues {
            gt,
            pred,
            images,
            json,
        } => {
            if !images.is_dir() {
                return Err(
                    BadInput(format!("{} is not a folder of crops", images.display())).into(),
                );
            }
            let table =
                signnav::eval::cue_table::score_cues(&read_json(&gt)?, &read_json(&pred)?, &images);
            if table.all.cues == 0 {
                return Err(BadInput(format!(
                    "{} has no text cues to score (is it the ground truth?)",
                    gt.display()
                ))
                .into());
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&table)?)?;
            } else {
                out!("{table}")?;
            }
            Ok(Outcome::Success)
        }
        EvalCommand::Detection {
            gt,
            pred,
            box_format,
            gt_box_format,
            json,
        } => {
            let s = signnav::eval::detection::score_detection(
                &read_json(&gt)?,
                &read_json(&pred)?,
                gt_box_format,
                box_format,
            );
            if s.images == 0 || s.ground_truth_boxes == 0 {
                return Err(BadInput(format!(
                    "{} has {} images and {} ground-truth boxes: nothing to score \
                     (are --gt and --pred swapped?)",
                    gt.display(),
                    s.images,
                    s.ground_truth_boxes
                ))
                .into());
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&s)?)?;
                return Ok(Outcome::Success);
            }
            outln!(
                "sign detection: {} images, {} ground-truth boxes, {} detections",
                s.images,
                s.ground_truth_boxes,
                s.detections
            )?;
            outln!(
                "{:<8} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8}",
                "area",
                "maxDets",
                "AP@0.25",
                "AP@0.5",
                "AP@0.75",
                "AP mean",
                "AR mean"
            )?;
            for area in ["all", "small", "medium", "large"] {
                for md in [1, 10, 100] {
                    let get = |iou: &str| {
                        s.metrics
                            .iter()
                            .find(|m| m.area == area && m.max_dets == md && m.iou == iou)
                    };
                    let f = |m: Option<&signnav::eval::detection::DetectionMetric>, ap: bool| {
                        m.map_or("-".to_string(), |m| {
                            format!("{:.3}", if ap { m.ap } else { m.ar })
                        })
                    };
                    outln!(
                        "{:<8} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8}",
                        area,
                        md,
                        f(get("0.25"), true),
                        f(get("0.5"), true),
                        f(get("0.75"), true),
                        f(get("mean"), true),
                        f(get("mean"), false)
                    )?;
                }
            }
            if !s.problems.is_empty() {
                outln!("{} input problems (see --json)", s.problems.len())?;
            }
            Ok(Outcome::Success)
        }
        EvalCommand::Calibrate {
            gt,
            pred,
            exclude,
            out,
            source,
        } => {
            super::run_files::RunFiles::new()
                .input("--gt", Some(&gt))
                .input("--pred", Some(&pred))
                .input("--exclude", exclude.as_deref())
                .output("--out", out.as_deref())
                .check()?;
            let (gt_json, pred_json) = (read_json(&gt)?, read_json(&pred)?);
            {
                // Calibrating on no answers would write a confident, empty model.
                let mut problems = Vec::new();
                let g = load_ground_truth(&gt_json, false, &mut problems);
                let p = load_predictions(&pred_json, false, &mut problems);
                require_overlap(&g, &p, &pred, problems.len())?;
            }
            let c = signnav::eval::calibrate::calibrate(
                &gt_json,
                &pred_json,
                &read_list(&exclude)?,
                &source,
            );
            outln!(
                "calibrated on {} signs ({} input problems): {} read fully right ({:.3}); on the others:",
                c.signs,
                c.problems.len(),
                c.perfect_signs,
                c.model.perfect_reading_rate
            )?;
            for (kind, k, r) in [
                ("text", &c.text, &c.model.text),
                ("symbol", &c.symbol, &c.model.symbol),
            ] {
                outln!(
                    "  {kind:<6} {} cues: dropped {:.3}, wrong direction {:.3}, corrupted name {:.3}; {} invented",
                    k.ground_truth, r.drop_rate, r.wrong_direction_rate, r.name_corruption_rate, k.invented
                )?;
            }
            outln!(
                "  invented cues: chance {:.3} for each of two slots per sign",
                c.model.hallucination_rate
            )?;
            if let Some(out) = out {
                super::write_output(&out, &serde_json::to_string_pretty(&c.model)?)?;
            }
            Ok(Outcome::Success)
        }
        EvalCommand::FullPipeline {
            gt,
            matched,
            exclude,
            min_iou,
            strict,
            symbol_sim,
            json,
        } => {
            let matched = read_json(&matched)?;
            let gt = read_json(&gt)?;
            let exclude = read_list(&exclude)?;
            let embedder = symbol_embedder(symbol_sim)?;
            let (scores, symbols) = if let Some(mut embedder) = embedder {
                let mut failures = Vec::new();
                let bar = super::spinner("scoring", "symbol comparisons", quiet);
                let mut sim = counted_similarity(&mut embedder, &bar, &mut failures);
                let scores = signnav::eval::recognition::score_full_pipeline_with(
                    &matched, &gt, &exclude, min_iou, strict, &mut sim,
                );
                drop(sim);
                bar.finish_and_clear();
                if let Some(e) = failures.first() {
                    return Err(anyhow::anyhow!("symbol embeddings failed: {e}"));
                }
                (scores, "MiniLM")
            } else {
                let scores = score_full_pipeline(&matched, &gt, &exclude, min_iou, strict);
                (scores, "char-set")
            };
            if scores.matched_detections == 0 && scores.readable_ground_truth_signs == 0 {
                return Err(BadInput(format!(
                    "no detection matched and no readable ground-truth sign ({} input \
                     problems): are the files swapped or empty?",
                    scores.problems.len()
                ))
                .into());
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&scores)?)?;
            } else {
                outln!(
                    "full pipeline ({} rules, substring text, {symbols} symbols): precision {}/{} ({:.1}%), recall {}/{} ({:.1}%)",
                    if strict { "strict" } else { "original" },
                    scores.understood,
                    scores.matched_detections,
                    100.0 * scores.precision,
                    scores.understood,
                    scores.readable_ground_truth_signs,
                    100.0 * scores.recall
                )?;
                if !scores.problems.is_empty() {
                    outln!("{} input problems (see --json)", scores.problems.len())?;
                }
            }
            Ok(Outcome::Success)
        }
    }
}
