//! `signnav trigger IMAGE`: would this frame wake the sign detector? With `--map`, which of
//! the floor plan's places it names.

use crate::cli::stdout::outln;

use super::ocr::load_rgb;
use super::Outcome;
use anyhow::Context;
use clap::Args;
use signnav::onnx_runtime::models_dir;
use signnav::perception::ocr::OcrEngine;
use signnav::perception::trigger::SignTrigger;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct TriggerArgs {
    /// Camera frame to test (PNG or JPEG).
    pub image: PathBuf,
    /// Floor plan whose place names the trigger looks for.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Print the decision and the lines read as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: TriggerArgs) -> anyhow::Result<Outcome> {
    super::require_ocr_models()?;
    let image = load_rgb(&args.image)?;
    let places = super::map_place_names(args.map.as_deref())?;
    let ocr = OcrEngine::load(&models_dir()).context("loading the OCR models")?;
    let mut trigger = SignTrigger::new(ocr, places);
    let decision = trigger.decide(&image).context("running the trigger")?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&decision)?)?;
    } else {
        outln!(
            "{}: {}",
            if decision.fire { "fire" } else { "no" },
            decision.reason
        )?;
        for p in &decision.places_seen {
            outln!("  {} (read {:?}, score {:.2})", p.place, p.text, p.score)?;
        }
        eprintln!("{:.1} ms", decision.total_ms);
    }
    Ok(if decision.fire {
        Outcome::Success
    } else {
        Outcome::Failed
    })
}
