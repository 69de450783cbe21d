//! `signnav detect IMAGE...`: sign boxes with scores, written as `signnav eval detection`
//! reads them (`--box-format xyxy`).

use super::ocr::load_rgb;
use super::{BadInput, Outcome};
use anyhow::Context;
use clap::{Args, ValueEnum};
use signnav::onnx_runtime::models_dir;
use signnav::perception::detect::{
    BoardDetector, OnnxDetector, OnnxDetectorConfig, SignDetector, VlmDetector,
    VLM_DETECTION_PROMPT,
};
use signnav::perception::ocr::OcrEngine;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum DetectorKind {
    /// OCR lines grown into uniform panels (offline, the OCR models only).
    Builtin,
    /// An exported open-vocabulary detector (--onnx-config FILE.toml).
    Onnx,
    /// Boxes from a vision-language model (the VLM flags).
    Vlm,
}

#[derive(Args, Debug)]
pub struct DetectArgs {
    /// Images to detect signs in.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// builtin (classical board detector), onnx (a model named by --onnx-config) or vlm (asks the endpoint for boxes).
    #[arg(long, value_enum, default_value_t = DetectorKind::Builtin)]
    pub detector: DetectorKind,
    /// TOML with the ONNX detector's settings (model, image_input, input_width,
    /// input_height, mean, std, prompt_token_ids, text_input, text_mask_input,
    /// boxes_output, scores_output, box_layout, scores_are_logits, score_threshold).
    #[arg(long)]
    pub onnx_config: Option<PathBuf>,
    #[command(flatten)]
    pub vlm: super::parse::VlmArgs,
    /// Write the detections (JSON list) to FILE, or `-` for stdout (the default).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

pub fn run(args: DetectArgs, quiet: bool) -> anyhow::Result<Outcome> {
    if matches!(args.detector, DetectorKind::Builtin) {
        super::require_ocr_models()?;
    }
    super::run_files::RunFiles::new()
        .inputs("IMAGES", &args.images)
        .input("--onnx-config", args.onnx_config.as_deref())
        .input("--vlm-config", args.vlm.vlm_config.as_deref())
        .input("--prompt", args.vlm.prompt.as_deref())
        .output("--out", Some(&args.out))
        .output_folder("--save-answers", args.vlm.save_answers.as_deref())
        .check()?;
    let mut detector: Box<dyn SignDetector> = match args.detector {
        DetectorKind::Builtin => Box::new(BoardDetector::new(
            OcrEngine::load(&models_dir()).context("loading the OCR models")?,
        )),
        DetectorKind::Onnx => {
            let path = args
                .onnx_config
                .as_ref()
                .ok_or_else(|| BadInput("--detector onnx needs --onnx-config FILE.toml".into()))?;
            let text = signnav::input_file::read_to_string(
                path,
                signnav::input_file::MAX_SETTINGS_FILE_BYTES,
            )
            .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
            let config: OnnxDetectorConfig =
                toml::from_str(&text).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
            config
                .check()
                .map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
            Box::new(OnnxDetector::load(&models_dir(), config)?)
        }
        DetectorKind::Vlm => Box::new(VlmDetector {
            reader: args.vlm.reader()?,
            prompt: VLM_DETECTION_PROMPT.to_string(),
        }),
    };
    // One bad image costs its own results, not everyone's: each failure is listed with
    // its reason, and the command exits 1 if any image failed.
    let mut out = Vec::new();
    let mut failed = 0usize;
    // A VLM or ONNX batch can take minutes: show how far it is (not for one or two images).
    let bar = super::progress_bar(
        args.images.len() as u64,
        "images",
        quiet || args.images.len() < 3,
    );
    for path in &args.images {
        bar.inc(1);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let detections = load_rgb(path).and_then(|image| {
            detector
                .detect(&image)
                .with_context(|| format!("detecting signs in {}", path.display()))
        });
        match detections {
            Ok(detections) => {
                for d in detections {
                    out.push(serde_json::json!({"image": name, "bbox": d.bbox, "score": d.score}));
                }
            }
            Err(e) => {
                failed += 1;
                bar.suspend(|| eprintln!("error: {}: {e:#}", path.display()));
            }
        }
    }
    bar.finish_and_clear();
    super::write_output(&args.out, &serde_json::to_string_pretty(&out)?)?;
    if failed > 0 {
        eprintln!(
            "{failed} of {} images failed; the results of the others were written",
            args.images.len()
        );
        return Ok(Outcome::Failed);
    }
    Ok(Outcome::Success)
}
