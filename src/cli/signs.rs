//! `signnav signs generate`: a seeded set of varied sign crops with their ground truth in
//! the paper's annotation format, to score a sign reader with `signnav eval recognition`.

use super::{BadInput, Outcome};
use crate::sim::sign_set::{generate_sign, ground_truth_json, style_record, MAX_SIGNS};
use anyhow::Context;
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum SignsCommand {
    /// Write N generated sign crops (`DIR/crops/*.png`), their ground truth
    /// (`DIR/gt_annotation.json`) and how each was drawn (`DIR/styles.jsonl`).
    Generate(GenerateArgs),
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// How many signs.
    #[arg(long, default_value_t = 500)]
    pub count: u64,
    /// The set's seed: sign i of seed s is the same everywhere.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (created).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(cmd: SignsCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match cmd {
        SignsCommand::Generate(args) => generate(args, quiet),
    }
}

fn generate(args: GenerateArgs, quiet: bool) -> anyhow::Result<Outcome> {
    if args.count == 0 || args.count > MAX_SIGNS {
        return Err(BadInput(format!("--count must be 1 to {MAX_SIGNS}")).into());
    }
    let crops = args.out.join("crops");
    std::fs::create_dir_all(&crops).with_context(|| format!("creating {}", crops.display()))?;
    let styles_path = args.out.join("styles.jsonl");
    let mut styles = std::io::BufWriter::new(
        std::fs::File::create(&styles_path)
            .with_context(|| format!("creating {}", styles_path.display()))?,
    );
    let bar = super::progress_bar(args.count, "signs", quiet);
    let mut signs = Vec::new();
    for i in 0..args.count {
        let g = generate_sign(args.seed, i);
        let path = crops.join(format!("{}.png", g.key));
        g.crop
            .save(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        writeln!(styles, "{}", style_record(&g))?;
        // The ground truth needs only the cues; drop the pixels as we go.
        signs.push(crate::sim::sign_set::GeneratedSign {
            crop: image::RgbImage::new(g.crop.width(), g.crop.height()),
            ..g
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    styles.flush()?;
    let gt_path = args.out.join("gt_annotation.json");
    std::fs::write(&gt_path, serde_json::to_string(&ground_truth_json(&signs))?)
        .with_context(|| format!("writing {}", gt_path.display()))?;
    if !quiet {
        eprintln!(
            "{} signs in {} (ground truth {}); score a reader with \
             `signnav read {} --json --out PRED.json` then \
             `signnav eval recognition --gt {} --pred PRED.json`",
            args.count,
            crops.display(),
            gt_path.display(),
            crops.display(),
            gt_path.display()
        );
    }
    Ok(Outcome::Success)
}
