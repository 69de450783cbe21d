//! What a mission streams to files as it runs, shared by `mission`, `replay` and `ros
//! mission`: the recording and the tick log as JSON lines (flushed at each line), the MCAP
//! file fed from the mission's sinks (and a simulated robot's drivers), and the first
//! error any of them met, reported when the run ends (the run itself goes on).

use anyhow::Context;
use signnav::floorplan::FloorPlan;
use signnav::mission::{Mission, MissionOutcome};
use signnav::replay::RecordingHeader;
use std::path::Path;
use std::sync::Arc;

/// The first error a streamed output met (a full disk); reported when the run ends.
pub(crate) type StreamErrors = Arc<std::sync::Mutex<Option<String>>>;

/// A run's MCAP file, fed by the mission's sinks; `None` once closed or after an error.
pub(crate) type SharedMcap = Arc<std::sync::Mutex<Option<signnav::mcap_run::McapRun>>>;

fn note_stream_error(errors: &StreamErrors, message: String) {
    if let Ok(mut first) = errors.lock() {
        first.get_or_insert(message);
    }
}

/// Opens `--mcap` (the floor plan's markers written first), with what the run is (its
/// header's fields as metadata, the tree it runs as attachments).
pub(crate) fn open_mcap(
    outputs: &super::shared_args::ReportArgs,
    plan: &Arc<FloorPlan>,
    header: &RecordingHeader,
    tree: &signnav::bt::Behavior<signnav::bt::Action>,
) -> anyhow::Result<Option<SharedMcap>> {
    let Some(path) = &outputs.mcap else {
        return Ok(None);
    };
    let options = signnav::mcap_run::McapOptions {
        scan_every_ticks: outputs.mcap_scan_every,
        image_every_frames: outputs.mcap_images_every,
    };
    let mut run = signnav::mcap_run::McapRun::create(path, Arc::clone(plan), header.dt_s, options)?;
    let fields = [
        ("source", header.source.clone()),
        ("map", header.map.clone()),
        ("goal", header.goal.clone()),
        (
            "start_node_id",
            if header.start_known {
                header.start_node_id.to_string()
            } else {
                "unknown".into()
            },
        ),
        ("seed", header.seed.to_string()),
        ("strategy", header.strategy.name().to_string()),
        ("perception", header.perception.clone()),
        ("max_time_s", header.max_time_s.to_string()),
        ("signnav_version", env!("CARGO_PKG_VERSION").to_string()),
    ];
    run.describe(
        fields
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        tree,
    )?;
    Ok(Some(Arc::new(std::sync::Mutex::new(Some(run)))))
}

/// Writes to the shared file with `write`; on an error drops the file (the run goes on;
/// the error is reported when it ends). Every feed of the file goes through here.
pub(crate) fn write_mcap(
    shared: &SharedMcap,
    errors: &StreamErrors,
    write: impl FnOnce(&mut signnav::mcap_run::McapRun) -> Result<(), signnav::mcap_run::McapError>,
) {
    let Ok(mut guard) = shared.lock() else { return };
    if let Some(run) = guard.as_mut() {
        if let Err(e) = write(run) {
            note_stream_error(errors, format!("writing the MCAP file: {e}"));
            *guard = None;
        }
    }
}

/// A sink of `T`s that feeds them to the shared file through [`write_mcap`].
pub(crate) fn mcap_sink<T: ?Sized>(
    shared: &SharedMcap,
    errors: &StreamErrors,
    write: impl Fn(&mut signnav::mcap_run::McapRun, &T) -> Result<(), signnav::mcap_run::McapError>
        + Send
        + 'static,
) -> impl FnMut(&T) + Send + 'static {
    let (shared, errors) = (Arc::clone(shared), Arc::clone(errors));
    move |item: &T| write_mcap(&shared, &errors, |run| write(run, item))
}

/// Feeds `mcap` from `mission`'s world calls, belief samples, events and tree ticks.
pub(crate) fn stream_mcap<W: signnav::world::World>(
    mission: &mut Mission<W>,
    mcap: Option<&SharedMcap>,
    errors: &StreamErrors,
) {
    let Some(shared) = mcap else { return };
    mission.on_record(mcap_sink(shared, errors, |run, call| run.call(call)));
    mission.on_belief(mcap_sink(shared, errors, |run, sample| run.belief(sample)));
    mission.on_belief_mass(mcap_sink(shared, errors, |run, snapshot| {
        run.belief_mass(snapshot)
    }));
    mission.on_event(mcap_sink(shared, errors, |run, event| run.event(event)));
    mission.on_tick_log(mcap_sink(shared, errors, |run, entry| run.tick(entry)));
}

/// Closes a run's MCAP file with the robot's map, the report and the summary.
pub(crate) fn close_mcap(
    mcap: Option<SharedMcap>,
    outcome: &MissionOutcome,
    path: Option<&Path>,
    errors: &StreamErrors,
    quiet: bool,
) {
    let (Some(mcap), Some(path)) = (mcap, path) else {
        return;
    };
    let Some(run) = mcap.lock().ok().and_then(|mut m| m.take()) else {
        return;
    };
    match run.finish(outcome) {
        Ok(counts) => {
            if !quiet {
                let total: u64 = counts.values().sum();
                eprintln!(
                    "wrote {}: {total} messages on {} topics",
                    path.display(),
                    counts.len()
                );
            }
        }
        Err(e) => note_stream_error(errors, format!("writing {}: {e}", path.display())),
    }
}

/// A JSON-lines file written line by line as the run goes, flushed at each line, so a
/// killed run leaves everything up to its last line.
fn line_stream(
    path: &Path,
    errors: &StreamErrors,
) -> anyhow::Result<impl FnMut(&dyn erased::Line)> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = std::io::LineWriter::new(file);
    let errors = Arc::clone(errors);
    let label = path.display().to_string();
    Ok(move |line: &dyn erased::Line| {
        use std::io::Write;
        let result = line
            .json()
            .map_err(|e| e.to_string())
            .and_then(|text| writeln!(out, "{text}").map_err(|e| e.to_string()));
        if let Err(e) = result {
            if let Ok(mut first) = errors.lock() {
                first.get_or_insert_with(|| format!("writing {label}: {e}"));
            }
        }
    })
}

mod erased {
    /// Anything written as one JSON line.
    pub trait Line {
        fn json(&self) -> serde_json::Result<String>;
    }
    impl<T: serde::Serialize> Line for T {
        fn json(&self) -> serde_json::Result<String> {
            serde_json::to_string(self)
        }
    }
}

/// Streams the recording (header first) and the tick log of `mission` to their files.
pub(crate) fn stream_outputs<W: signnav::world::World>(
    mission: &mut Mission<W>,
    record: Option<(&Path, &RecordingHeader)>,
    tick_log: Option<&Path>,
    errors: &StreamErrors,
) -> anyhow::Result<()> {
    if let Some((path, header)) = record {
        let mut write = line_stream(path, errors)?;
        write(header);
        mission.on_record(move |call| write(call));
    }
    if let Some(path) = tick_log {
        let mut write = line_stream(path, errors)?;
        mission.on_tick_log(move |entry| write(entry));
    }
    Ok(())
}
