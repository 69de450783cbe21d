//! COCO-style detection AP and AR, computed exactly as pycocotools' `COCOeval` does for
//! boxes (one category, no crowd regions): 101-point interpolated precision, greedy
//! matching of detections in descending score order (stable on ties), area ranges
//! small `<= 32^2` <= medium `<= 96^2` <= large (pycocotools' inclusive bounds),
//! maxDets 1/10/100, at IoU 0.25, 0.5 and 0.75 and their mean (the paper's columns).
//! `fixtures/coco/` holds a case generated with pycocotools itself
//! (`scripts/coco_reference.py`); the tests match it within 1e-9.

use super::recognition::ItemProblem;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

/// How boxes are written. Never guessed: the caller says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BoxFormat {
    /// `[x1, y1, x2, y2]`
    Xyxy,
    /// `[cx, cy, w, h]` (the released ground truth)
    Cxcywh,
    /// `[x, y, w, h]` (COCO)
    Xywh,
}

/// A box as pycocotools keeps it: `[x, y, w, h]`.
fn to_xywh(b: [f64; 4], format: BoxFormat) -> [f64; 4] {
    match format {
        BoxFormat::Xywh => b,
        BoxFormat::Xyxy => [b[0], b[1], b[2] - b[0], b[3] - b[1]],
        BoxFormat::Cxcywh => [b[0] - b[2] / 2.0, b[1] - b[3] / 2.0, b[2], b[3]],
    }
}

fn iou(d: &[f64; 4], g: &[f64; 4]) -> f64 {
    let w = (d[0] + d[2]).min(g[0] + g[2]) - d[0].max(g[0]);
    if w <= 0.0 {
        return 0.0;
    }
    let h = (d[1] + d[3]).min(g[1] + g[3]) - d[1].max(g[1]);
    if h <= 0.0 {
        return 0.0;
    }
    let i = w * h;
    i / (d[2] * d[3] + g[2] * g[3] - i)
}

pub const IOU_THRESHOLDS: [f64; 3] = [0.25, 0.5, 0.75];
pub const MAX_DETS: [usize; 3] = [1, 10, 100];
pub const AREAS: [(&str, f64, f64); 4] = [
    ("all", 0.0, 1e10),
    ("small", 0.0, 1024.0),
    ("medium", 1024.0, 9216.0),
    ("large", 9216.0, 1e10),
];

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectionMetric {
    /// `0.25`, `0.5`, `0.75` or `mean`.
    pub iou: String,
    pub area: String,
    pub max_dets: usize,
    /// -1 where there is nothing to score (pycocotools' convention).
    pub ap: f64,
    pub ar: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectionScores {
    pub images: usize,
    pub ground_truth_boxes: usize,
    pub detections: usize,
    pub metrics: Vec<DetectionMetric>,
    pub problems: Vec<ItemProblem>,
}

struct Det {
    bbox: [f64; 4],
    score: f64,
}

fn read_box(v: Option<&Value>) -> Option<[f64; 4]> {
    let a = v?.as_array()?;
    if a.len() != 4 {
        return None;
    }
    let mut b = [0.0; 4];
    for (i, x) in a.iter().enumerate() {
        b[i] = x.as_f64().filter(|f| f.is_finite())?;
    }
    Some(b)
}

fn image_key(path: &str) -> String {
    path.rsplit('/').next().unwrap_or(path).to_string()
}

struct ImageEval {
    /// Per IoU threshold: for each kept detection (score order), matched and ignored.
    matched: Vec<Vec<bool>>,
    ignored: Vec<Vec<bool>>,
    scores: Vec<f64>,
    gt_ignored: Vec<bool>,
}

fn evaluate_image(gts: &[[f64; 4]], dets: &[Det], area: (f64, f64)) -> Option<ImageEval> {
    if gts.is_empty() && dets.is_empty() {
        return None;
    }
    let outside = |b: &[f64; 4]| {
        let a = b[2] * b[3];
        a < area.0 || a > area.1
    };
    // Ground truth: non-ignored first, stable.
    let mut g_order: Vec<usize> = (0..gts.len()).collect();
    g_order.sort_by_key(|&i| outside(&gts[i]));
    let gt_ignored: Vec<bool> = g_order.iter().map(|&i| outside(&gts[i])).collect();
    // Detections: descending score, stable, at most the largest maxDets.
    let mut d_order: Vec<usize> = (0..dets.len()).collect();
    d_order.sort_by(|&a, &b| dets[b].score.total_cmp(&dets[a].score));
    d_order.truncate(MAX_DETS[MAX_DETS.len() - 1]);
    let t_count = IOU_THRESHOLDS.len();
    let mut matched = vec![vec![false; d_order.len()]; t_count];
    let mut ignored = vec![vec![false; d_order.len()]; t_count];
    for (ti, &t) in IOU_THRESHOLDS.iter().enumerate() {
        let mut gt_taken = vec![false; g_order.len()];
        for (di, &d) in d_order.iter().enumerate() {
            let mut best = t.min(1.0 - 1e-10);
            let mut m: Option<usize> = None;
            for (gi, &g) in g_order.iter().enumerate() {
                if gt_taken[gi] {
                    continue;
                }
                if m.is_some_and(|m| !gt_ignored[m]) && gt_ignored[gi] {
                    break;
                }
                let o = iou(&dets[d].bbox, &gts[g]);
                if o < best {
                    continue;
                }
                best = o;
                m = Some(gi);
            }
            if let Some(m) = m {
                ignored[ti][di] = gt_ignored[m];
                matched[ti][di] = true;
                gt_taken[m] = true;
            }
        }
        for (di, &d) in d_order.iter().enumerate() {
            if !matched[ti][di] && outside(&dets[d].bbox) {
                ignored[ti][di] = true;
            }
        }
    }
    Some(ImageEval {
        matched,
        ignored,
        scores: d_order.iter().map(|&d| dets[d].score).collect(),
        gt_ignored,
    })
}

/// Scores detections (`[{"image", "bbox", "score"}]`) against ground truth in the
/// sign-understanding layout.
pub fn score_detection(
    gt: &Value,
    pred: &Value,
    gt_format: BoxFormat,
    pred_format: BoxFormat,
) -> DetectionScores {
    let mut problems = Vec::new();
    let mut images: BTreeMap<String, (Vec<[f64; 4]>, Vec<Det>)> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for (i, im) in gt.as_array().into_iter().flatten().enumerate() {
        let Some(path) = im.get("imagePath").and_then(Value::as_str) else {
            problems.push(ItemProblem {
                item: format!("image #{i}"),
                problem: "missing imagePath".into(),
            });
            continue;
        };
        let key = image_key(path);
        let entry = images.entry(key.clone()).or_insert_with(|| {
            order.push(key.clone());
            (Vec::new(), Vec::new())
        });
        for (j, ann) in im
            .get("annotation")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
        {
            match read_box(ann.get("boundingBox")) {
                Some(b) => entry.0.push(to_xywh(b, gt_format)),
                None => problems.push(ItemProblem {
                    item: format!("{key} annotation {j}"),
                    problem: "boundingBox is not 4 finite numbers".into(),
                }),
            }
        }
    }
    let mut detections = 0;
    for (i, d) in pred.as_array().into_iter().flatten().enumerate() {
        let Some(path) = d
            .get("image")
            .or_else(|| d.get("frame_path"))
            .and_then(Value::as_str)
        else {
            problems.push(ItemProblem {
                item: format!("detection #{i}"),
                problem: "missing image".into(),
            });
            continue;
        };
        let key = image_key(path);
        let (Some(b), Some(score)) = (
            read_box(d.get("bbox")),
            d.get("score").and_then(Value::as_f64),
        ) else {
            problems.push(ItemProblem {
                item: format!("detection #{i}"),
                problem: "needs bbox (4 numbers) and score".into(),
            });
            continue;
        };
        match images.get_mut(&key) {
            Some(entry) => {
                entry.1.push(Det {
                    bbox: to_xywh(b, pred_format),
                    score,
                });
                detections += 1;
            }
            None => problems.push(ItemProblem {
                item: format!("detection #{i}"),
                problem: format!("image {key} has no ground truth"),
            }),
        }
    }
    let ground_truth_boxes = images.values().map(|v| v.0.len()).sum();
    let recall_thresholds: Vec<f64> = (0..=100)
        .map(|i| if i == 100 { 1.0 } else { i as f64 * 0.01 })
        .collect();
    let mut metrics = Vec::new();
    for &(area_name, lo, hi) in &AREAS {
        let evals: Vec<ImageEval> = order
            .iter()
            .filter_map(|k| images.get(k))
            .filter_map(|(g, d)| evaluate_image(g, d, (lo, hi)))
            .collect();
        for &max_det in &MAX_DETS {
            let mut precision = vec![vec![-1.0; recall_thresholds.len()]; IOU_THRESHOLDS.len()];
            let mut recall = vec![-1.0; IOU_THRESHOLDS.len()];
            let npig = evals
                .iter()
                .map(|e| e.gt_ignored.iter().filter(|x| !**x).count())
                .sum::<usize>();
            if npig > 0 {
                let mut all: Vec<(f64, usize, usize)> = Vec::new();
                for (ei, e) in evals.iter().enumerate() {
                    for di in 0..e.scores.len().min(max_det) {
                        all.push((e.scores[di], ei, di));
                    }
                }
                // Stable on ties, like numpy's mergesort.
                all.sort_by(|a, b| b.0.total_cmp(&a.0));
                for ti in 0..IOU_THRESHOLDS.len() {
                    let (mut tp, mut fp) = (0.0f64, 0.0f64);
                    let mut rc = Vec::with_capacity(all.len());
                    let mut pr = Vec::with_capacity(all.len());
                    for &(_, ei, di) in &all {
                        let e = &evals[ei];
                        if e.ignored[ti][di] {
                            // Neither a true nor a false positive; cumsum repeats.
                        } else if e.matched[ti][di] {
                            tp += 1.0;
                        } else {
                            fp += 1.0;
                        }
                        rc.push(tp / npig as f64);
                        pr.push(tp / (fp + tp + f64::EPSILON));
                    }
                    recall[ti] = rc.last().copied().unwrap_or(0.0);
                    for i in (1..pr.len()).rev() {
                        if pr[i] > pr[i - 1] {
                            pr[i - 1] = pr[i];
                        }
                    }
                    let mut q = vec![0.0; recall_thresholds.len()];
                    for (ri, &r) in recall_thresholds.iter().enumerate() {
                        let pi = rc.partition_point(|&x| x < r);
                        if pi >= pr.len() {
                            break;
                        }
                        q[ri] = pr[pi];
                    }
                    precision[ti] = q;
                }
            }
            let mean = |v: &mut dyn Iterator<Item = f64>| {
                let kept: Vec<f64> = v.filter(|x| *x > -1.0).collect();
                if kept.is_empty() {
                    -1.0
                } else {
                    kept.iter().sum::<f64>() / kept.len() as f64
                }
            };
            for ti in 0..=IOU_THRESHOLDS.len() {
                let (name, ap, ar) = if ti == IOU_THRESHOLDS.len() {
                    (
                        "mean".to_string(),
                        mean(&mut precision.iter().flatten().copied()),
                        mean(&mut recall.iter().copied()),
                    )
                } else {
                    (
                        format!("{}", IOU_THRESHOLDS[ti]),
                        mean(&mut precision[ti].iter().copied()),
                        mean(&mut std::iter::once(recall[ti])),
                    )
                };
                metrics.push(DetectionMetric {
                    iou: name,
                    area: area_name.to_string(),
                    max_dets: max_det,
                    ap,
                    ar,
                });
            }
        }
    }
    DetectionScores {
        images: order.len(),
        ground_truth_boxes,
        detections,
        metrics,
        problems,
    }
}
