//! The floor plans a bench runs on: the files of `--maps` (a file or a folder of
//! `*.geojson`), or with no `--maps`, `./maps` where it is a folder (a checkout) and else
//! the embedded hospital, so that an installed `signnav bench` runs from any folder.

use super::{plan_with_faults, BadInput};
use anyhow::Context;
use signnav::floorplan::perturb::SignageFaults;
use signnav::floorplan::{FloorPlan, DEFAULT_MAP_GEOJSON};
use std::path::{Path, PathBuf};

/// The folder a bench without `--maps` looks in first.
const CHECKOUT_MAPS: &str = "maps";

pub(super) enum BenchMap {
    File(PathBuf),
    /// The hospital built into the binary (`maps/hospital.geojson` of the checkout).
    Embedded,
}

impl BenchMap {
    /// How messages name it.
    pub(super) fn label(&self) -> String {
        match self {
            BenchMap::File(path) => path.display().to_string(),
            BenchMap::Embedded => "the embedded hospital".to_string(),
        }
    }

    /// The path a rerun hint gives to `--map` or `map perturb`: `None` for the embedded
    /// hospital, which a mission runs on without `--map`.
    pub(super) fn rerun_path(&self) -> Option<String> {
        match self {
            BenchMap::File(path) => Some(path.display().to_string()),
            BenchMap::Embedded => None,
        }
    }

    /// The plan with the run's signage faults applied.
    pub(super) fn load(&self, faults: &SignageFaults, seed: u64) -> anyhow::Result<FloorPlan> {
        let file = match self {
            BenchMap::Embedded => {
                let json: serde_json::Value = serde_json::from_str(DEFAULT_MAP_GEOJSON)
                    .map_err(|e| BadInput(format!("embedded map: {e}")))?;
                return plan_with_faults(json, "hospital", faults, seed);
            }
            BenchMap::File(file) => file,
        };
        if faults.is_none() {
            return Ok(FloorPlan::load(file).map_err(|e| BadInput(e.to_string()))?);
        }
        let text =
            signnav::input_file::read_to_string(file, signnav::input_file::MAX_TEXT_FILE_BYTES)
                .with_context(|| format!("reading {}", file.display()))?;
        let json: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| BadInput(format!("{}: {e}", file.display())))?;
        let name = file
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "map".into());
        plan_with_faults(json, &name, faults, seed)
    }
}

/// The maps of `--maps` (a file, or every `*.geojson` of a folder, by name), or without
/// it those of `./maps`, else the embedded hospital.
pub(super) fn bench_maps(maps: Option<&Path>) -> anyhow::Result<Vec<BenchMap>> {
    let folder_or_file = match maps {
        Some(path) => path,
        None if Path::new(CHECKOUT_MAPS).is_dir() => Path::new(CHECKOUT_MAPS),
        None => return Ok(vec![BenchMap::Embedded]),
    };
    if !folder_or_file.is_dir() {
        return Ok(vec![BenchMap::File(folder_or_file.to_path_buf())]);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(folder_or_file)
        .with_context(|| format!("reading {}", folder_or_file.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "geojson"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BadInput(format!(
            "no *.geojson floor plans in {}",
            folder_or_file.display()
        ))
        .into());
    }
    Ok(files.into_iter().map(BenchMap::File).collect())
}
