//! What a board lists, in the order a wayfinding designer gives up lines when the board
//! is full. The tiers, highest first:
//!
//! 1. **Room-number ranges** down each way ("Rooms 201 to 212", [`super::ranges`]), at most
//!    half the board: a range stands for every room of a run, so it is how a far room is
//!    signed at all, and a chain of boards breaks where one is left off.
//! 2. **Major destinations** ([`Place::is_major_destination`]: wings, entrances, lifts,
//!    stairs, toilets) within `major_distance_m`, the first exit among them, ranked at
//!    half their distance; **departments** (named places that are not numbered rooms:
//!    "Cardiology", "Cafe") within `department_distance_m`, and the nearest room by name,
//!    at their distance.
//! 3. Further exits, then (4) the other rooms by name, nearest first.
//!
//! Within a tier lower ranks go first; the chosen lines are printed nearest first.

use super::ranges::{self, RangeLine};
use super::{Line, Nearby, PlaceFacts, SignageOptions};
use crate::floorplan::{FloorPlan, Place};

fn is_exit(place: &Place) -> bool {
    place
        .category
        .as_deref()
        .is_some_and(|c| c.eq_ignore_ascii_case("exit"))
}

/// The lines of a board at `junction` with room for `capacity`, from `group` (places in
/// reach, one per name, nearest first, with their walking distances).
pub(super) fn select(
    plan: &FloorPlan,
    junction: usize,
    group: &[(f64, usize)],
    (nearby, facts): (&Nearby, &PlaceFacts),
    options: &SignageOptions,
    capacity: usize,
) -> Vec<Line> {
    let mut ranges: Vec<RangeLine> = if options.room_ranges {
        ranges::range_lines(plan, junction, facts, nearby)
            .into_iter()
            .filter(|r| {
                r.nearest_m <= options.max_distance_m && group.iter().any(|e| e.1 == r.nearest)
            })
            .collect()
    } else {
        Vec::new()
    };
    ranges.truncate(capacity.div_ceil(2));
    let held: std::collections::BTreeSet<usize> = ranges
        .iter()
        .flat_map(|r| r.members.iter().copied())
        .collect();
    // (tier, rank, distance, line): within a tier by rank. Majors and departments share
    // one, a major ranked at half its distance: a department round the corner is worth
    // a line more than a wing across the building.
    let mut candidates: Vec<(u8, f64, f64, Line)> = ranges
        .into_iter()
        .map(|r| (1, r.nearest_m, r.nearest_m, Line::Range(r)))
        .collect();
    let mut exit_listed = false;
    let mut room_by_name_listed = false;
    for &(d, p) in group {
        let place = &plan.places[p];
        if held.contains(&p) || (place.is_major_destination() && d > options.major_distance_m) {
            continue;
        }
        let (tier, rank) = if place.is_major_destination() {
            if is_exit(place) && std::mem::replace(&mut exit_listed, true) {
                (3, d)
            } else {
                (2, d / 2.0)
            }
        } else if (facts.printed[p].is_none() && d <= options.department_distance_m)
            || !std::mem::replace(&mut room_by_name_listed, true)
        {
            (2, d)
        } else {
            (4, d)
        };
        candidates.push((tier, rank, d, Line::Place(p)));
    }
    candidates.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    candidates.truncate(capacity);
    candidates.sort_by(|a, b| a.2.total_cmp(&b.2));
    candidates.into_iter().map(|(_, _, _, line)| line).collect()
}
