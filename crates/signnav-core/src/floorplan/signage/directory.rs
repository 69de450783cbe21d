//! The boards at a lift or stairs landing: a level directory, as a building signs its
//! floors where a visitor chooses to go up, down or along. A visitor who cannot find a
//! department on this floor walks to the lifts (every board of the level signs them, as a
//! major destination) and reads there what lies up and what lies down.
//!
//! Lines, at most [`SignageOptions::directory_lines`]: the landing's own places ("you are
//! here"), then the places whose way from here starts up or down the shaft (major
//! destinations first, rooms as number ranges, nearest first; the other levels' lifts and
//! stairs after them), then this level's places as any junction board lists them. Each
//! name once (the caller keeps the nearest place of each).

use super::{Line, Nearby, PlaceFacts, SignageOptions};
use crate::floorplan::FloorPlan;

/// Places with their walking distances, nearest first.
type Group = Vec<(f64, usize)>;

/// The lines of a board at `landing` (a node with a way to another level), in board order.
pub(super) fn lines(
    plan: &FloorPlan,
    landing: usize,
    by_distance: &[(f64, usize)],
    (nearby, facts): (&Nearby, &PlaceFacts),
    options: &SignageOptions,
) -> Vec<Line> {
    let off_level = |p: usize| plan.first_level_change(landing, &nearby.field(p)) != 0;
    let here: Vec<usize> = by_distance
        .iter()
        .filter(|e| e.0 == 0.0)
        .map(|e| e.1)
        .collect();
    let (off, on): (Group, Group) = by_distance
        .iter()
        .copied()
        .filter(|e| e.0 > 0.0)
        .partition(|&(_, p)| off_level(p));
    // The other levels' landings say least (each is "up" or "down" the same shaft): last.
    let (off_landings, off): (Group, Group) = off
        .into_iter()
        .partition(|&(_, p)| super::is_landing(&plan.places[p]));
    let capacity = options.directory_lines.max(1);
    let mut out: Vec<Line> = here.into_iter().map(Line::Place).collect();
    for group in [off, off_landings, on] {
        let room = capacity.saturating_sub(out.len());
        if room == 0 || group.is_empty() {
            continue;
        }
        out.extend(super::lines::select(
            plan,
            landing,
            &group,
            (nearby, facts),
            options,
            room,
        ));
    }
    out.truncate(capacity);
    out
}

#[cfg(test)]
mod tests {
    use crate::floorplan::check::{check_cues, CueVerdict};
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;

    /// On generated buildings of two and three levels (seeds no rule was tuned on): every
    /// lift and stairs landing on a signed level carries a board, its up and down arrows
    /// name places whose way from the landing starts up or down the shaft (checked by
    /// `map check`'s own rule), and a board elsewhere never says up or down.
    #[test]
    fn landings_sign_the_other_levels_up_and_down() {
        let mut vertical_cues = 0;
        for (seed, levels) in [(21u64, 2usize), (22, 3), (23, 2)] {
            let value = generate(&GenerateOptions {
                seed,
                levels,
                junctions: 25 * levels,
                places_per_junction: 1.5,
                ..GenerateOptions::default()
            })
            .unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let verdicts = check_cues(&plan, &plan.signs);
            for (sign, cues) in plan.signs.iter().zip(&verdicts) {
                let anchor = plan.sign_anchor_node(sign).unwrap();
                let landing = plan
                    .outgoing_walkable(anchor)
                    .into_iter()
                    .any(|e| plan.nodes[plan.edge_end(e)].level != plan.nodes[anchor].level);
                for (cue, verdict) in cues {
                    let sense = cue.dir.vertical_sense();
                    if sense == 0 {
                        continue;
                    }
                    vertical_cues += 1;
                    assert!(landing, "seed {seed}: {cue:?} away from a lift or stairs");
                    assert_eq!(*verdict, CueVerdict::Agrees, "seed {seed}: {cue:?}");
                    let (p, _) = plan.find_place(&cue.place).unwrap_or((usize::MAX, 0.0));
                    if p != usize::MAX && crate::room_range::RoomRange::parse(&cue.place).is_none()
                    {
                        let d = plan.distances_to(&plan.namesake_access_nodes(p));
                        assert_eq!(plan.first_level_change(anchor, &d).signum(), sense);
                    }
                }
            }
            // Some landing's board names another level's place.
            let signed: std::collections::BTreeSet<usize> = plan
                .signs
                .iter()
                .filter(|s| {
                    s.cues
                        .iter()
                        .any(|c| matches!(c.dir.vertical_sense(), 1 | -1))
                })
                .filter_map(|s| plan.sign_anchor_node(s))
                .collect();
            assert!(!signed.is_empty(), "seed {seed}: no landing signed");
        }
        assert!(vertical_cues >= 20, "{vertical_cues} up/down cues");
    }
}
