//! The boards' worth: `signs` run again on the same episodes with every board taken down
//! (the `no-boards` row), and the difference printed after the table.

use crate::cli::stdout::outln;

use signnav::bench::BenchSummary;
use signnav::floorplan::FloorPlan;
use signnav::mission::Strategy;
use std::sync::Arc;

/// One row kind of the table: a strategy on the building as signed, or `signs` with every
/// board taken down (`no-boards`), whose difference is what the boards are worth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Arm {
    pub(super) strategy: Strategy,
    pub(super) boards: bool,
    /// The signage bound: `mapless` with perfect reading and ideal sensors, so what it
    /// misses is the building's signage, not the robot's perception.
    pub(super) bound: bool,
}

impl Arm {
    pub(super) fn name(self) -> &'static str {
        if self.bound {
            SIGN_BOUND
        } else if self.boards {
            self.strategy.name()
        } else {
            NO_BOARDS
        }
    }

    /// The sensor model the arm runs with: its own for the signage bound.
    pub(super) fn sensors(self, asked: signnav::sim::Sensors) -> signnav::sim::Sensors {
        if self.bound {
            signnav::sim::Sensors::Ideal
        } else {
            asked
        }
    }

    /// The perception the arm runs with: perfect reading for the signage bound.
    pub(super) fn perception(self, asked: &'static str) -> &'static str {
        if self.bound {
            "oracle"
        } else {
            asked
        }
    }

    /// Whether the arm runs under this sensor choice: the signage bound has its own
    /// sensors, so it runs once, with the first.
    pub(super) fn runs_with(
        self,
        sensors: signnav::sim::Sensors,
        first: signnav::sim::Sensors,
    ) -> bool {
        !self.bound || sensors == first
    }

    /// The building this arm runs on: as signed, or with its boards taken down.
    pub(super) fn plan<'a>(
        self,
        signed: &'a Arc<FloorPlan>,
        bare: &'a Option<Arc<FloorPlan>>,
    ) -> &'a Arc<FloorPlan> {
        match bare {
            Some(bare) if !self.boards => bare,
            _ => signed,
        }
    }
}

/// `signed` with every board taken down, where an arm runs on it (built once per plan).
pub(super) fn bare_if_needed(arms: &[Arm], signed: &Arc<FloorPlan>) -> Option<Arc<FloorPlan>> {
    arms.iter()
        .any(|a| !a.boards)
        .then(|| Arc::new(signed.without_signs()))
}

/// The row label of `signs` run with every board taken down.
const NO_BOARDS: &str = "no-boards";

/// The row label of the signage bound (`mapless`, perfect reading, ideal sensors).
pub(super) const SIGN_BOUND: &str = "sign-bound";

/// The strategies compared, each on the building as signed; `signs` once more with no
/// boards right after it (unless `--no-boards-worth`), and the signage bound right after
/// `mapless` (unless `--no-sign-bound`).
pub(super) fn arms(strategies: &[Strategy], worth: bool, bound: bool) -> Vec<Arm> {
    let mut arms = Vec::new();
    for &strategy in strategies {
        arms.push(Arm {
            strategy,
            boards: true,
            bound: false,
        });
        if worth && strategy == Strategy::Signs {
            arms.push(Arm {
                strategy,
                boards: false,
                bound: false,
            });
        }
        if bound && strategy == Strategy::Mapless {
            arms.push(Arm {
                strategy,
                boards: true,
                bound: true,
            });
        }
    }
    arms
}

/// What the boards are worth on one map (or row) and sensor model: `signs` with the
/// boards minus `signs` with none, on the same episodes.
#[derive(Clone, Debug, serde::Serialize)]
pub(super) struct BoardsWorth {
    map: String,
    sensors: String,
    spl_with: f64,
    spl_without: f64,
    spl_worth: f64,
    success_with: f64,
    success_without: f64,
    success_worth: f64,
    boards_read_per_mission: f64,
}

/// The boards' worth for every (map, sensors) that has both rows, printed after the table.
pub(super) fn boards_worth(summaries: &[BenchSummary]) -> Vec<BoardsWorth> {
    let mut out = Vec::new();
    for with in summaries
        .iter()
        .filter(|s| s.strategy == Strategy::Signs.name())
    {
        let Some(without) = summaries
            .iter()
            .find(|s| s.strategy == NO_BOARDS && s.map == with.map && s.sensors == with.sensors)
        else {
            continue;
        };
        let r3 = |v: f64| (v * 1000.0).round() / 1000.0;
        out.push(BoardsWorth {
            map: with.map.clone(),
            sensors: with.sensors.clone(),
            spl_with: r3(with.mean_spl),
            spl_without: r3(without.mean_spl),
            spl_worth: r3(with.mean_spl - without.mean_spl),
            success_with: r3(with.success_rate),
            success_without: r3(without.success_rate),
            success_worth: r3(with.success_rate - without.success_rate),
            boards_read_per_mission: (with.mean_signs_read * 100.0).round() / 100.0,
        });
    }
    out
}

/// Prints the boards' worth after the table (nothing when no row has both arms).
pub(super) fn print_boards_worth(
    worth: &[BoardsWorth],
) -> Result<(), crate::cli::stdout::StdoutError> {
    if !worth.is_empty() {
        outln!()?;
        outln!("boards' worth (signs with the boards minus signs with none, same episodes):")?;
        for w in worth {
            outln!(
                "  {:<18} {:<7} SPL {:.3} - {:.3} = {:+.3}   success {:.3} - {:.3} = {:+.3}   {:.2} boards read a mission",
                w.map,
                w.sensors,
                w.spl_with,
                w.spl_without,
                w.spl_worth,
                w.success_with,
                w.success_without,
                w.success_worth,
                w.boards_read_per_mission
            )?;
        }
    }
    Ok(())
}
