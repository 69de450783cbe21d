//! `signnav-map`: check a floor plan and list its places with nothing but the core crate
//! (no perception, simulator, ROS bridge or network crate in the build), for a robot's
//! deployment scripts and CI. The same checks as `signnav map check` and `signnav map
//! places`. Exit codes: 0 a good plan, 2 a bad or missing file (docs/FORMATS.md).

use clap::{Parser, Subcommand};
use signnav_core::floorplan::check::{place_listing, summarize};
use signnav_core::floorplan::FloorPlan;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "signnav-map",
    version,
    about = "Check a floor plan and list its places"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a floor plan and summarise it; exit 2 with the reasons when it is bad.
    Check {
        /// The floor plan (GeoJSON, docs/FORMATS.md section 2).
        file: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// List the places of a floor plan (the goals a mission accepts).
    Places {
        /// The floor plan (GeoJSON).
        file: PathBuf,
        /// As JSON lines.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let (file, json, places) = match &cli.command {
        Command::Check { file, json } => (file, *json, false),
        Command::Places { file, json } => (file, *json, true),
    };
    let plan = match FloorPlan::load(file) {
        Ok(plan) => plan,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let printed = if places {
        place_listing(&plan).iter().try_for_each(|p| {
            if json {
                serde_json::to_string(p).map(|line| println!("{line}"))
            } else {
                println!("{p}");
                Ok(())
            }
        })
    } else {
        let summary = summarize(&plan);
        if json {
            serde_json::to_string_pretty(&summary).map(|text| println!("{text}"))
        } else {
            print!("{summary}");
            Ok(())
        }
    };
    match printed {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
