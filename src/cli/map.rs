//! `signnav map check` and `signnav map signage`.

use super::{load_map, write_output, BadInput, Outcome};
use crate::floorplan::check::summarize;
use crate::floorplan::signage::{add_signs_to_geojson, generate_signs, SignageOptions};
use anyhow::Context;
use clap::Subcommand;
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum MapCommand {
    /// Validate a floor plan and summarise it; exit 2 with the reasons when it is bad.
    Check {
        file: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Place signs at the junctions of a graph that has none.
    Signage {
        file: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Places listed per board, nearest first.
        #[arg(long, default_value_t = 8)]
        places_per_sign: usize,
        /// Places farther than this walking distance are not listed.
        #[arg(long, default_value_t = 2000.0)]
        max_distance_m: f64,
    },
}

pub fn run(cmd: MapCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match cmd {
        MapCommand::Check { file, json } => {
            let loaded = load_map(Some(&file))?;
            let summary = summarize(&loaded.plan);
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print!("{summary}");
            }
            Ok(Outcome::Success)
        }
        MapCommand::Signage {
            file,
            out,
            places_per_sign,
            max_distance_m,
        } => {
            if places_per_sign == 0 || !(max_distance_m.is_finite() && max_distance_m > 0.0) {
                return Err(BadInput(
                    "--places-per-sign must be >= 1 and --max-distance-m > 0".into(),
                )
                .into());
            }
            let loaded = load_map(Some(&file))?;
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            let original: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| BadInput(e.to_string()))?;
            let options = SignageOptions {
                places_per_sign,
                max_distance_m,
                ..SignageOptions::default()
            };
            let signs = generate_signs(&loaded.plan, &options);
            let with_signs = add_signs_to_geojson(&original, &signs);
            write_output(&out, &serde_json::to_string(&with_signs)?)?;
            if !quiet {
                let cues: usize = signs.iter().map(|s| s.cues.len()).sum();
                eprintln!(
                    "placed {} signs with {} cues at the junctions of {}; wrote {}",
                    signs.len(),
                    cues,
                    loaded.label,
                    out.display()
                );
            }
            Ok(Outcome::Success)
        }
    }
}
