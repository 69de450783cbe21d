//! Recording runs and replaying them offline.
//!
//! A recording is JSON lines: a header naming the format version and the mission's
//! inputs, then one line per request the core made to its world with the response it
//! got. Replaying serves the responses back in order, so the same tree on the same
//! recording makes the same decisions and writes the same report, byte for byte. With
//! another tree or map the requests diverge; the replay notes where and goes on with the
//! recorded responses of the same kind, showing what would have changed.

use crate::bt::{Action, Behavior};
use crate::mission::RecordedCall;
use crate::world::{World, WorldRequest, WorldResponse};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};
use std::mem::discriminant;

pub const RECORDING_FORMAT: &str = "signnav-recording";
/// 2: the sensor-only boundary (junction/corridor locations, opening handles, tracker
/// ids, relative levels); version 1 recordings carried floor-plan indices.
pub const RECORDING_VERSION: u32 = 2;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingHeader {
    pub format: String,
    pub version: u32,
    /// Where the run came from: `sim`, or `ros` for a real robot.
    pub source: String,
    pub map: String,
    pub goal: String,
    pub start_node_id: i64,
    /// False for a run whose start nobody knew (a ROS mission): `start_node_id` is then
    /// only a placeholder, and the replay judges the run as the mission did.
    #[serde(
        default = "start_known_by_default",
        skip_serializing_if = "Clone::clone"
    )]
    pub start_known: bool,
    pub seed: u64,
    pub strategy: crate::mission::Strategy,
    pub perception: String,
    pub max_time_s: f64,
    pub dt_s: f64,
    pub success_radius_m: f64,
    /// Yaw of the odometry frame in the floor plan at the start, degrees (told to the
    /// `oracle` strategy only).
    #[serde(default)]
    pub start_yaw_deg: f64,
    /// The mission's `skip_boards_when_sure`. Recordings made before it existed have
    /// none: their robot read every board, and so does their replay.
    #[serde(
        default = "read_every_board_before_the_field",
        skip_serializing_if = "Option::is_none"
    )]
    pub skip_boards_when_sure: Option<f64>,
    /// The servo's options (viewpoint margin, camera height), written where they differ
    /// from the simulator's defaults (a robot's): the replay must stand where it stood.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<crate::servo::ServoOptions>,
    /// The camera the viewpoints were worked out for, written where it is not the
    /// simulator's 640x480 at 90 degrees (a robot's, from its `camera_info`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<crate::camera::CameraIntrinsics>,
    pub tree: Behavior<Action>,
}

/// `skip_boards_when_sure` of a recording that predates it: above 1, every board read.
fn read_every_board_before_the_field() -> Option<f64> {
    Some(crate::mission::READ_EVERY_BOARD)
}

fn start_known_by_default() -> bool {
    true
}

#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub header: RecordingHeader,
    pub calls: Vec<RecordedCall>,
    /// The number of a last line cut short (no newline, not JSON: the recording process
    /// was killed while writing it), which was left out.
    pub cut_short_line: Option<usize>,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("reading recording: {0}")]
    Io(#[from] std::io::Error),
    #[error("recording line {line}: {reason}")]
    Bad { line: usize, reason: String },
}

impl Recording {
    pub fn write_to(&self, mut out: impl Write) -> std::io::Result<()> {
        serde_json::to_writer(&mut out, &self.header)?;
        out.write_all(b"\n")?;
        for call in &self.calls {
            serde_json::to_writer(&mut out, call)?;
            out.write_all(b"\n")?;
        }
        Ok(())
    }

    pub fn read_from(mut input: impl BufRead) -> Result<Recording, RecordingError> {
        // Each line bounded: `/dev/zero` or a file with no newline is one endless line.
        let mut lines = std::iter::from_fn(move || {
            crate::input_file::read_line_ended(&mut input, crate::input_file::MAX_LINE_BYTES)
                .transpose()
        })
        .enumerate()
        .peekable();
        let header_line = match lines.next() {
            Some((_, line)) => line?.0,
            None => {
                return Err(RecordingError::Bad {
                    line: 1,
                    reason: "empty file".into(),
                })
            }
        };
        let header: RecordingHeader =
            serde_json::from_str(&header_line).map_err(|e| RecordingError::Bad {
                line: 1,
                reason: format!("not a recording header: {e}"),
            })?;
        if header.format != RECORDING_FORMAT {
            return Err(RecordingError::Bad {
                line: 1,
                reason: format!(
                    "format is {:?}, expected {RECORDING_FORMAT:?}",
                    header.format
                ),
            });
        }
        if header.version > RECORDING_VERSION {
            return Err(RecordingError::Bad {
                line: 1,
                reason: format!(
                    "format version {} is newer than this signnav reads ({RECORDING_VERSION})",
                    header.version
                ),
            });
        }
        if header.version < RECORDING_VERSION {
            return Err(RecordingError::Bad {
                line: 1,
                reason: format!(
                    "format version {} predates the sensor-only world boundary (version \
                     {RECORDING_VERSION}); record the run again with this signnav",
                    header.version
                ),
            });
        }
        let mut calls = Vec::new();
        let mut cut_short_line = None;
        while let Some((i, line)) = lines.next() {
            let (line, ended) = line?;
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str(&line) {
                Ok(call) => calls.push(call),
                // The last line, without its newline: cut by a kill mid-write.
                Err(_) if !ended && lines.peek().is_none() => cut_short_line = Some(i + 1),
                Err(e) => {
                    return Err(RecordingError::Bad {
                        line: i + 1,
                        reason: e.to_string(),
                    })
                }
            }
        }
        Ok(Recording {
            header,
            calls,
            cut_short_line,
        })
    }
}

/// Where a replay first asked something the recording did not hold.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// Index of the recorded call that was expected.
    pub call_index: usize,
    pub recorded_tick: u64,
    pub expected: WorldRequest,
    pub asked: WorldRequest,
}

/// A world that answers from a recording.
pub struct ReplayWorld {
    calls: Vec<RecordedCall>,
    cursor: usize,
    pub divergences: Vec<Divergence>,
    /// Set when the replay asks past the last call ([`ReplayWorld::stop_at_end`]).
    ran_out: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    asked_past_the_end: bool,
}

/// How far ahead to look for a response of the same kind after a divergence.
const RESYNC_WINDOW: usize = 64;

impl ReplayWorld {
    pub fn new(calls: Vec<RecordedCall>) -> ReplayWorld {
        ReplayWorld {
            calls,
            cursor: 0,
            divergences: Vec::new(),
            ran_out: None,
            asked_past_the_end: false,
        }
    }

    /// Sets `flag` when the replay asks past the recording's last call (an interrupted
    /// run ends there): the mission stops at its next tick instead of meeting a world
    /// that answers nothing.
    pub fn stop_at_end(mut self, flag: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Self {
        self.ran_out = Some(flag);
        self
    }

    /// Whether the replay asked past the recording's last call.
    pub fn ran_past_the_end(&self) -> bool {
        self.asked_past_the_end
    }

    /// Calls of the recording the replay never asked for.
    pub fn unused_calls(&self) -> usize {
        self.calls.len().saturating_sub(self.cursor)
    }
}

impl World for ReplayWorld {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        let Some(next) = self.calls.get(self.cursor) else {
            self.asked_past_the_end = true;
            if let Some(flag) = &self.ran_out {
                flag.store(true, std::sync::atomic::Ordering::SeqCst);
            }
            return WorldResponse::Unavailable {
                reason: "the recording has ended".into(),
            };
        };
        if &next.request == request {
            self.cursor += 1;
            return next.response.clone();
        }
        self.divergences.push(Divergence {
            call_index: self.cursor,
            recorded_tick: next.tick,
            expected: next.request.clone(),
            asked: request.clone(),
        });
        let end = (self.cursor + RESYNC_WINDOW).min(self.calls.len());
        match (self.cursor..end)
            .find(|&i| discriminant(&self.calls[i].request) == discriminant(request))
        {
            Some(i) => {
                self.cursor = i + 1;
                self.calls[i].response.clone()
            }
            None => WorldResponse::Unavailable {
                reason: "the recording holds no answer to this request here".into(),
            },
        }
    }
}
