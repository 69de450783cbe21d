//! `signnav map check` and `signnav map signage`.

use crate::cli::stdout::{out, outln};

use super::{load_map, write_output, BadInput, Outcome};
use anyhow::Context;
use clap::Subcommand;
use signnav::floorplan::check::summarize;
use signnav::floorplan::signage::{add_signs_to_geojson, SignageOptions};
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum MapCommand {
    /// Validate a floor plan and summarise it; exit 2 with the reasons when it is bad.
    Check {
        /// The floor plan (GeoJSON, docs/FORMATS.md section 2).
        file: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Place signs at the junctions of a graph that has none.
    Signage {
        /// The floor plan to place boards on (GeoJSON).
        file: PathBuf,
        /// Where to write the floor plan with its boards.
        #[arg(long)]
        out: PathBuf,
        /// Places listed per board, nearest first.
        #[arg(long, default_value_t = 8)]
        places_per_sign: usize,
        /// Places farther than this walking distance are not listed.
        #[arg(long, default_value_t = 2000.0, value_parser = super::shared_args::positive_metres)]
        max_distance_m: f64,
        /// Rooms and departments farther than this walking distance are not listed (a
        /// board names the wing of a far room); major destinations are, to
        /// --max-distance-m.
        #[arg(long, default_value_t = signnav::floorplan::signage::ROOM_DISTANCE_M, value_parser = super::shared_args::positive_metres)]
        room_distance_m: f64,
        /// No name boards over departments' doors (named places with no category that
        /// are not numbered rooms); areas keep theirs.
        #[arg(long)]
        no_department_boards: bool,
        /// No zone directories: the way into each wing, entrance or other area is signed
        /// as any junction is, without the places nearest it listed first.
        #[arg(long)]
        no_zone_directories: bool,
    },
    /// Write a seeded procedural building (corridors, halls, places, lifts, signs).
    Generate(GenerateArgs),
    /// Write a copy whose boards lie: missing, wrong arrows, stale names, swapped,
    /// phantom places, contradicting neighbours (seeded; each changed board says how in
    /// `metadata.fault`).
    Perturb {
        /// The floor plan (GeoJSON).
        file: PathBuf,
        /// Where to write the perturbed floor plan.
        #[arg(long)]
        out: PathBuf,
        /// Seed of the choice of boards and cues: the same seed gives the same file.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[command(flatten)]
        faults: SignageFaultArgs,
    },
    /// Import an OpenStreetMap indoor map (Simple Indoor Tagging; .osm XML or .osm.pbf)
    /// as a floor plan: corridors to centre lines, rooms through their doors, lifts and
    /// stairs across levels; says what it dropped and why.
    Import {
        /// The OSM file (`.osm`, or `.osm.pbf`).
        file: PathBuf,
        /// Where to write the floor plan (GeoJSON).
        #[arg(long)]
        out: PathBuf,
        /// Print the import report as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// List the places of a floor plan: name, level, category, aliases (the goals a
    /// mission accepts).
    Places {
        /// The floor plan (GeoJSON).
        file: PathBuf,
        /// As JSON lines.
        #[arg(long)]
        json: bool,
    },
}

/// Signage faults by share (0 to 1), for `map perturb` and `bench`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SignageFaultArgs {
    /// Share of boards taken down.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub remove_signs: f64,
    /// Share of cues whose arrow points another way (90 to 180 degrees off).
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub wrong_cues: f64,
    /// Share of cues printed with a place's old name ("Tower B" as "Block B").
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub stale_names: f64,
    /// Share of boards whose cues are swapped with another board's.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub swap_cues: f64,
    /// Share of boards given a cue naming a place the plan does not have.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub phantom_places: f64,
    /// Share of boards with a second board beside them disagreeing on every arrow.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub contradictory: f64,
    /// Share of boards partly hidden from below (30-60% of their height: drawn in
    /// `--perception rendered`; in `noisy` the hidden lines are not read).
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub occluded: f64,
}

impl SignageFaultArgs {
    pub fn faults(&self) -> Result<signnav::floorplan::perturb::SignageFaults, BadInput> {
        let faults = signnav::floorplan::perturb::SignageFaults {
            remove_signs: self.remove_signs,
            wrong_cues: self.wrong_cues,
            stale_names: self.stale_names,
            swap_cues: self.swap_cues,
            phantom_places: self.phantom_places,
            contradictory: self.contradictory,
            occluded: self.occluded,
        };
        faults.validate().map_err(|e| BadInput(e.to_string()))?;
        Ok(faults)
    }
}

/// `signnav map generate`: every feature has a flag; `--mixed` draws them all from the seed.
#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// Where to write the floor plan (GeoJSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the building: the same seed and flags give the same file.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Draw size, levels, layout and every feature from the seed (the flags below are
    /// then ignored): the buildings of `bench --generated`.
    #[arg(long)]
    pub mixed: bool,
    /// Corridor junctions over all levels (4 to 5,000).
    #[arg(long, default_value_t = 40)]
    pub junctions: usize,
    /// Levels (floors), joined by lifts and stairs.
    #[arg(long, default_value_t = 1)]
    pub levels: usize,
    /// Corridor layout: grid or irregular.
    #[arg(long, value_enum, default_value_t = signnav::floorplan::generate::Layout::Grid)]
    pub layout: signnav::floorplan::generate::Layout,
    /// Open halls per level.
    #[arg(long, default_value_t = 0)]
    pub halls: usize,
    /// Share of the corridors beyond a spanning tree that are built (loops).
    #[arg(long, default_value_t = 0.3, value_parser = super::shared_args::share)]
    pub loops: f64,
    /// Share of junctions with a dead-end spur.
    #[arg(long, default_value_t = 0.1, value_parser = super::shared_args::share)]
    pub dead_ends: f64,
    /// Places (doors of shops, wards...) per junction, on average.
    #[arg(long, default_value_t = 0.4, value_parser = super::shared_args::per_unit)]
    pub places_per_junction: f64,
    /// Share of places whose door lies on a corridor's own line.
    #[arg(long, default_value_t = 0.15, value_parser = super::shared_args::share)]
    pub doors_on_line: f64,
    /// Share of loop corridors that are one way.
    #[arg(long, default_value_t = 0.0, value_parser = super::shared_args::share)]
    pub one_way: f64,
    /// Share of junctions with boards (0.34: every third junction).
    #[arg(long, default_value_t = 1.0, value_parser = super::shared_args::share)]
    pub sign_density: f64,
    /// Give "Toilets" and "Lift Lobby" a distinct name on each floor.
    #[arg(long)]
    pub unique_names: bool,
    /// No look-alike names (Tower A/B, Exit 1/11).
    #[arg(long)]
    pub no_near_names: bool,
    /// No wards reachable only through their tower.
    #[arg(long)]
    pub no_nested_places: bool,
    /// No name boards over departments' doors (their door plates only); also with
    /// `--mixed`.
    #[arg(long)]
    pub no_department_boards: bool,
    /// No zone directories at the ways into areas (`map signage --no-zone-directories`);
    /// also with `--mixed`.
    #[arg(long)]
    pub no_zone_directories: bool,
}

impl GenerateArgs {
    pub fn options(&self) -> signnav::floorplan::generate::GenerateOptions {
        if self.mixed {
            return signnav::floorplan::generate::GenerateOptions {
                department_boards: !self.no_department_boards,
                zone_directories: !self.no_zone_directories,
                ..signnav::floorplan::generate::GenerateOptions::mixed(self.seed)
            };
        }
        signnav::floorplan::generate::GenerateOptions {
            seed: self.seed,
            junctions: self.junctions,
            levels: self.levels,
            layout: self.layout,
            halls_per_level: self.halls,
            loops: self.loops,
            dead_ends: self.dead_ends,
            places_per_junction: self.places_per_junction,
            doors_on_line: self.doors_on_line,
            one_way: self.one_way,
            sign_density: self.sign_density,
            repeated_names: !self.unique_names,
            near_names: !self.no_near_names,
            nested_places: !self.no_nested_places,
            department_boards: !self.no_department_boards,
            zone_directories: !self.no_zone_directories,
        }
    }
}

pub fn run(cmd: MapCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match cmd {
        MapCommand::Check { file, json } => {
            let loaded = load_map(Some(&file))?;
            let summary = summarize(&loaded.plan);
            if summary.route_nodes == 0 || summary.walkable_edges == 0 {
                out!("{summary}")?;
                return Err(BadInput(format!(
                    "{}: {} nodes and {} walkable edges: a robot cannot go anywhere on it (edges need `startid`/`endid`; `metadata.type` virtual or hierarchical edges are not walkable)",
                    file.display(),
                    summary.nodes,
                    summary.walkable_edges
                ))
                .into());
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&summary)?)?;
            } else {
                out!("{summary}")?;
            }
            Ok(Outcome::Success)
        }
        MapCommand::Signage {
            file,
            out,
            places_per_sign,
            max_distance_m,
            room_distance_m,
            no_department_boards,
            no_zone_directories,
        } => {
            if places_per_sign == 0 || !(max_distance_m.is_finite() && max_distance_m > 0.0) {
                return Err(BadInput(
                    "--places-per-sign must be >= 1 and --max-distance-m > 0".into(),
                )
                .into());
            }
            super::run_files::RunFiles::new()
                .input("FILE", Some(&file))
                .output("--out", Some(&out))
                .check()?;
            let loaded = load_map(Some(&file))?;
            let text = signnav::input_file::read_to_string(
                &file,
                signnav::input_file::MAX_TEXT_FILE_BYTES,
            )
            .with_context(|| format!("reading {}", file.display()))?;
            let original: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| BadInput(e.to_string()))?;
            let options = SignageOptions {
                places_per_sign,
                max_distance_m,
                room_distance_m,
                department_boards: !no_department_boards,
                zone_directories: !no_zone_directories,
                ..SignageOptions::default()
            };
            // Thousands of junctions take seconds each thousand: a bar says how far it is.
            let bar = super::progress_bar(0, "junctions", quiet);
            let signs = signnav::floorplan::signage::generate_signs_with_progress(
                &loaded.plan,
                &options,
                &mut |done, of| {
                    bar.set_length(of as u64);
                    bar.set_position(done as u64);
                },
            );
            bar.finish_and_clear();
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
        MapCommand::Import { file, out, json } => import(&file, &out, json, quiet),
        MapCommand::Places { file, json } => {
            let loaded = load_map(Some(&file))?;
            for place in signnav::floorplan::check::place_listing(&loaded.plan) {
                if json {
                    outln!("{}", serde_json::to_string(&place)?)?;
                } else {
                    outln!("{place}")?;
                }
            }
            Ok(Outcome::Success)
        }
        MapCommand::Perturb {
            file,
            out,
            seed,
            faults,
        } => {
            let faults = faults.faults()?;
            super::run_files::RunFiles::new()
                .input("FILE", Some(&file))
                .output("--out", Some(&out))
                .check()?;
            let loaded = load_map(Some(&file))?;
            let text = signnav::input_file::read_to_string(
                &file,
                signnav::input_file::MAX_TEXT_FILE_BYTES,
            )
            .with_context(|| format!("reading {}", file.display()))?;
            let original: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| BadInput(e.to_string()))?;
            let (perturbed, summary) =
                signnav::floorplan::perturb::perturb_geojson(&original, &faults, seed);
            write_output(&out, &serde_json::to_string(&perturbed)?)?;
            if !quiet {
                eprintln!(
                    "{}: of {} boards, {} removed, {} swapped; {} arrows turned, {} names made \
                     stale, {} phantom places added, {} contradicting boards added, {} \
                     occluded; wrote {}",
                    loaded.label,
                    summary.signs_before,
                    summary.removed,
                    summary.swapped,
                    summary.wrong_cues,
                    summary.stale_names,
                    summary.phantom_cues,
                    summary.contradicting_signs_added,
                    summary.occluded,
                    out.display()
                );
            }
            Ok(Outcome::Success)
        }
        MapCommand::Generate(args) => {
            super::run_files::RunFiles::new()
                .output("--out", Some(&args.out))
                .check()?;
            let options = args.options();
            let started = std::time::Instant::now();
            // One call that takes seconds on thousands of junctions: a spinner says it runs.
            let bar = super::spinner("generating the building", "", quiet);
            let generated = signnav::floorplan::generate::generate(&options);
            bar.finish_and_clear();
            let json = generated.map_err(|e| match e {
                signnav::floorplan::generate::GenerateError::BadOption(m) => {
                    anyhow::Error::from(BadInput(m))
                }
                other => anyhow::Error::from(other),
            })?;
            write_output(&args.out, &serde_json::to_string(&json)?)?;
            if !quiet {
                let count = |kind: &str| {
                    json["features"].as_array().map_or(0, |f| {
                        f.iter()
                            .filter(|f| {
                                f.pointer("/properties/metadata/kind")
                                    .and_then(|k| k.as_str())
                                    == Some(kind)
                            })
                            .count()
                    })
                };
                eprintln!(
                    "generated {} ({} junctions asked, {} levels, {} places, {} signs) in {:.2} s; wrote {}",
                    json["name"].as_str().unwrap_or_default(),
                    options.junctions,
                    options.levels,
                    count("place"),
                    count("sign"),
                    started.elapsed().as_secs_f64(),
                    args.out.display()
                );
            }
            Ok(Outcome::Success)
        }
    }
}

/// `signnav map import`: a spinner with the bytes read, the plan written, the report.
fn import(
    file: &std::path::Path,
    out: &std::path::Path,
    json: bool,
    quiet: bool,
) -> anyhow::Result<Outcome> {
    super::run_files::RunFiles::new()
        .input("FILE", Some(file))
        .output("--out", Some(out))
        .check()?;
    let bar = super::spinner(&format!("importing {}", file.display()), "kB read", quiet);
    let imported = signnav::osm::import_file(file, &mut |bytes| bar.set_position(bytes / 1000));
    bar.finish_and_clear();
    let imported = imported.map_err(|e| match e {
        signnav::osm::OsmError::Io { .. } => anyhow::Error::from(e),
        other => anyhow::Error::from(BadInput(other.to_string())),
    })?;
    write_output(out, &serde_json::to_string(&imported.geojson)?)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&imported.report)?)?;
    } else if !quiet {
        eprint!("{}", imported.report);
        eprintln!("  wrote {}", out.display());
    }
    Ok(Outcome::Success)
}
