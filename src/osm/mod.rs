//! `signnav map import`: OpenStreetMap indoor maps (Simple Indoor Tagging, XML or PBF) to
//! a floor plan of docs/FORMATS.md section 2, with a report of what was kept and dropped.
//!
//! The pipeline: [`read`] the elements (bounded), classify them ([`features`]: walkable
//! space, paths, rooms, lifts, stairs), project them to east-north metres around the
//! building, [`assemble`] the route network per floor (centre lines of the union of the
//! walkable polygons from [`centreline`], doors joined to them, rooms reached through
//! their doors, rides between floors) and write it ([`network`]). The written plan is
//! loaded back with the ordinary loader, so what the importer writes is what every other
//! command reads, and the report's reachability comes from that plan.

pub mod assemble;
pub mod centreline;
pub mod features;
pub mod levels;
pub mod network;
pub mod read;

use serde::Serialize;
use serde_json::{json, Value};
use signnav_core::floorplan::{parse_floor_plan, FloorPlan};
use std::path::Path;

/// Why an import failed.
#[derive(Debug, thiserror::Error)]
pub enum OsmError {
    #[error("not an OpenStreetMap file: {0}")]
    NotOsm(String),
    #[error("malformed OpenStreetMap file: {0}")]
    Malformed(String),
    #[error("too large to import: {0}")]
    TooLarge(String),
    #[error("nothing walkable to import: {0}")]
    NothingWalkable(String),
    #[error("reading {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

/// The largest file read (a city district's extract is well under this).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// What an import kept, joined and dropped, and how well the result hangs together.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ImportReport {
    pub source: String,
    pub levels: Vec<i64>,
    pub walkable_polygons: usize,
    pub paths: usize,
    pub doors_joined: usize,
    pub rooms: usize,
    pub rooms_through_other_rooms: usize,
    pub rooms_without_doors_joined: usize,
    pub unconnected_rooms: usize,
    pub unnamed_rooms: usize,
    pub lifts: usize,
    pub staircases: usize,
    pub floor_links: usize,
    pub point_places: usize,
    /// Of the written plan.
    pub places: usize,
    pub route_nodes: usize,
    pub walkable_edges: usize,
    /// The entrance the share below is measured from, if the file maps one.
    pub main_entrance: Option<String>,
    /// Share of the named rooms (not areas) reachable from the main entrance.
    pub named_rooms_reachable: Option<f64>,
    pub import_s: f64,
    pub warnings: Vec<String>,
    pub dropped: Vec<String>,
}

impl std::fmt::Display for ImportReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "imported {} in {:.2} s", self.source, self.import_s)?;
        writeln!(f, "  levels           {:?}", self.levels)?;
        writeln!(
            f,
            "  places           {} ({} rooms, {} at points)",
            self.places, self.rooms, self.point_places
        )?;
        writeln!(
            f,
            "  route nodes      {} ({} walkable edges)",
            self.route_nodes, self.walkable_edges
        )?;
        writeln!(
            f,
            "  walkable space   {} polygons, {} paths, {} doors joined",
            self.walkable_polygons, self.paths, self.doors_joined
        )?;
        writeln!(
            f,
            "  between floors   {} lifts, {} staircases, {} rides",
            self.lifts, self.staircases, self.floor_links
        )?;
        writeln!(
            f,
            "  rooms            {} through another room, {} with no door joined to the nearest corridor, {} unconnected (dropped), {} with no name or number (not places)",
            self.rooms_through_other_rooms, self.rooms_without_doors_joined, self.unconnected_rooms, self.unnamed_rooms
        )?;
        match (&self.main_entrance, self.named_rooms_reachable) {
            (Some(e), Some(share)) => writeln!(
                f,
                "  reachable        {:.1} % of named rooms from {e:?}",
                100.0 * share
            )?,
            _ => writeln!(f, "  reachable        no main entrance mapped")?,
        }
        for w in self.warnings.iter().take(20) {
            writeln!(f, "  warning: {w}")?;
        }
        if self.warnings.len() > 20 {
            writeln!(
                f,
                "  ... {} more warnings (--json lists them all)",
                self.warnings.len() - 20
            )?;
        }
        for d in self.dropped.iter().take(20) {
            writeln!(f, "  dropped: {d}")?;
        }
        if self.dropped.len() > 20 {
            writeln!(
                f,
                "  ... {} more dropped (--json lists them all)",
                self.dropped.len() - 20
            )?;
        }
        Ok(())
    }
}

/// An imported building: the floor plan as GeoJSON, loaded, and the report.
pub struct Imported {
    pub geojson: Value,
    pub plan: FloorPlan,
    pub report: ImportReport,
}

/// Reads an OSM file (XML, or PBF by its `.pbf` name or its first bytes) and imports it.
pub fn import_file(path: &Path, progress: &mut dyn FnMut(u64)) -> Result<Imported, OsmError> {
    let io = |source| OsmError::Io {
        path: path.display().to_string(),
        source,
    };
    let size = crate::input_file::open(path, u64::MAX)
        .map_err(io)?
        .metadata()
        .map_err(io)?
        .len();
    if size > MAX_FILE_BYTES {
        return Err(OsmError::TooLarge(format!(
            "{size} bytes (at most {MAX_FILE_BYTES})"
        )));
    }
    let started = std::time::Instant::now();
    let mut head = [0u8; 64];
    let n = {
        use std::io::Read;
        let mut file = std::fs::File::open(path).map_err(io)?;
        file.read(&mut head).map_err(io)?
    };
    let looks_xml = head[..n].iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'<')
        || head[..n].starts_with(b"\xEF\xBB\xBF<");
    let limits = read::ReadLimits::default();
    let data = if looks_xml {
        let file = std::fs::File::open(path).map_err(io)?;
        read::read_xml(std::io::BufReader::new(file), &limits, progress)?
    } else if n == 0 {
        return Err(OsmError::NotOsm("an empty file".into()));
    } else {
        read::read_pbf(path, &limits)?
    };
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("imported")
        .to_string();
    let mut imported = import_data(&data, &stem)?;
    imported.report.source = path.display().to_string();
    imported.report.import_s = started.elapsed().as_secs_f64();
    Ok(imported)
}

/// Imports elements already read; `name` names the plan when no building name is tagged.
pub fn import_data(data: &read::OsmData, name: &str) -> Result<Imported, OsmError> {
    let mut report = ImportReport {
        dropped: data.skipped.clone(),
        ..ImportReport::default()
    };
    let frame = features::LocalFrame::around(&data.nodes);
    let features = features::features(data, &frame, &mut report.dropped);
    let network = assemble::assemble(data, &frame, &features, &mut report);
    // The file's name names the plan: a file holds many buildings (a station's hall, the
    // hotel beside it) and which of them the user means is theirs to say.
    let plan_name = name.to_string();
    let metadata = json!({
        "crs": {
            "type": "local_enu",
            "about": "metres east (x) and north (y) of the origin, an equirectangular projection of WGS 84",
            "origin_lat": frame.origin_lat,
            "origin_lon": frame.origin_lon,
        },
        "generator": { "command": "signnav map import", "levels": "OSM levels between floors (1.5) join the floor below" },
        "largest_building": building_name(data),
        "licence": "Derived from OpenStreetMap data (c) OpenStreetMap contributors, Open Database Licence (ODbL 1.0)",
    });
    let geojson = network.to_geojson(&plan_name, metadata);
    let plan = parse_floor_plan(&geojson.to_string(), &plan_name)
        .map_err(|e| OsmError::NothingWalkable(format!("the imported plan does not load: {e}")))?;
    if plan.walkable_edge_count() == 0 {
        return Err(OsmError::NothingWalkable(
            "no corridor, hall, platform or footway (indoor=corridor|area, highway=footway|corridor|steps, public_transport=platform)".into(),
        ));
    }
    fill_plan_stats(&plan, &mut report);
    Ok(Imported {
        geojson,
        plan,
        report,
    })
}

/// The name of the largest named building outline in the file, if any (for the plan's
/// metadata).
fn building_name(data: &read::OsmData) -> Option<String> {
    let frame = features::LocalFrame::around(&data.nodes);
    data.ways
        .iter()
        .filter(|w| w.tags.has("building") || w.tags.is("indoor", "building"))
        .filter_map(|w| {
            let name = w
                .tags
                .get("name")
                .map(str::trim)
                .filter(|n| !n.is_empty() && n.len() <= 120)?;
            let points: Vec<[f64; 2]> = w
                .refs
                .iter()
                .filter_map(|r| data.nodes.get(r))
                .map(|n| frame.project(n.lat, n.lon))
                .collect();
            // The shoelace area of the outline.
            let area: f64 = points
                .windows(2)
                .map(|p| p[0][0] * p[1][1] - p[1][0] * p[0][1])
                .sum::<f64>()
                .abs()
                / 2.0;
            Some((area, name.to_string()))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0).then_with(|| b.1.cmp(&a.1)))
        .map(|(_, name)| name)
}

fn fill_plan_stats(plan: &FloorPlan, report: &mut ImportReport) {
    let mut levels: Vec<i64> = plan.nodes.iter().map(|n| n.level).collect();
    levels.sort_unstable();
    levels.dedup();
    report.levels = levels;
    report.places = plan.places.len();
    report.route_nodes = plan.route_nodes().count();
    report.walkable_edges = plan.walkable_edge_count();
    let entrance = plan
        .places
        .iter()
        .find(|p| p.name == "Main Entrance" || p.aliases.iter().any(|a| a == "Main Entrance"))
        .or_else(|| {
            plan.places
                .iter()
                .find(|p| p.category.as_deref() == Some("entrance"))
        });
    if let Some(entrance) = entrance {
        let dist = plan.distances_to(&entrance.access_nodes);
        let rooms: Vec<_> = plan.places.iter().filter(|p| !p.is_area()).collect();
        let reachable = rooms
            .iter()
            .filter(|p| p.access_nodes.iter().any(|&n| dist[n].is_finite()))
            .count();
        report.main_entrance = Some(entrance.name.clone());
        report.named_rooms_reachable =
            (!rooms.is_empty()).then(|| reachable as f64 / rooms.len() as f64);
    }
}
