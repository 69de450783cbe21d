//! The bench table: what each column is (`bench --help`, the README's glossary), its
//! header and its rows.

use crate::cli::stdout::{outln, StdoutError};
use signnav::bench::BenchSummary;

/// What each column of the table is (`bench --help`, and the README's bench section).
pub(crate) const COLUMNS: &str = "Columns of the table:
  map         the floor plan (or, with --generated, a size or sign-density class)
  strategy    signs (boards, plates and the floor plan), no-boards (signs with every board
              taken down: the boards' worth is the difference), mapless (signs without
              the floor plan), sign-bound (mapless with perfect reading and ideal
              sensors: how well the building is signed), explore (no signs), oracle
              (told its start; an upper bound on finding the way, not on SPL: it also
              drives what the others read)
  sensors     noisy (the default sensor models), laser, ideal
  episodes    start/goal pairs run
  success     share that arrived
  SPL         success weighted by shortest path / path driven
  path/short  mean path driven over the shortest path
  signs       boards read per mission
  loc.after   median boards read when the belief first became sure (p >= 0.8), over
              the missions that became sure
  by board    of those, the share a board's update made sure (the rest: junctions,
              door plates)
  wrong       share of missions whose belief became sure of a wrong pose
  ok<=2sig    share whose best pose was right (3 m, 45 deg) once at most two boards
              had been read, among missions with a belief
  timecap     share that ran out of simulated time
  false       false arrivals (a count): the robot said it was at the goal where the
              world says it is not
  wall s      wall time of the row's run (- for sub-rows of a --generated run)
  ep ms       median wall time of one episode
  belief ms   mean wall time of one belief update";

pub(super) fn print_header() -> Result<(), StdoutError> {
    outln!(
        "{:<18} {:<9} {:<7} {:>8} {:>8} {:>6} {:>10} {:>6} {:>9} {:>8} {:>7} {:>9} {:>7} {:>6} {:>7} {:>8} {:>9}",
        "map",
        "strategy",
        "sensors",
        "episodes",
        "success",
        "SPL",
        "path/short",
        "signs",
        "loc.after",
        "by board",
        "wrong",
        "ok<=2sig",
        "timecap",
        "false",
        "wall s",
        "ep ms",
        "belief ms"
    )
}

/// One table row; `wall_s` is `None` for a sub-row (its episodes ran among the others').
pub(super) fn print_row(s: &BenchSummary, wall_s: Option<f64>) -> Result<(), StdoutError> {
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |x| format!("{x:.digits$}"));
    outln!(
        "{:<18} {:<9} {:<7} {:>8} {:>8.3} {:>6.3} {:>10.3} {:>6.2} {:>9} {:>8} {:>7.3} {:>9} {:>7.3} {:>6} {:>7} {:>8} {:>9}",
        s.map,
        s.strategy,
        s.sensors,
        s.episodes,
        s.success_rate,
        s.mean_spl,
        s.mean_path_over_shortest,
        s.mean_signs_read,
        opt(s.localized_after_signs_median, 1),
        opt(s.localized_by_boards_rate, 3),
        s.wrong_localization_rate,
        opt(s.correct_after_two_signs_rate, 3),
        s.time_capped_rate,
        s.false_arrivals,
        opt(wall_s, 2),
        opt(s.cost.map(|c| c.median_episode_ms), 0),
        opt(s.cost.and_then(|c| c.mean_belief_update_ms), 2),
    )
}
