//! Room-number ranges on generated boards ("Rooms 101 to 108"), as real wayfinding signs
//! rooms: a board cannot list every room of a wing by name, so it gives the run of
//! numbers that lies down each way. A range is only printed where it is true: the rooms
//! of one prefix and noun, sorted by number, are cut into runs whose shortest paths all
//! leave the junction by the same way, and a run of at least [`MIN_RUN`] rooms becomes one
//! line. So "Rooms 101 to 108" never holds a room that lies down another way.

use super::super::FloorPlan;
use crate::room_range::RoomNumber;

/// Rooms a run needs to be printed as a range (fewer are listed by name, if at all): a
/// pair printed as a range tells the belief less than the two names do (one target for
/// two doors), and on 300 generated episodes (seeds 910000-910099) ranges of two gave
/// `mapless` SR 0.397, of three 0.423, none 0.363, with `signs` SPL within 0.005.
pub(super) const MIN_RUN: usize = 3;

/// One range line: its text, the rooms it holds and the walking distance to the nearest.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct RangeLine {
    pub text: String,
    pub members: Vec<usize>,
    pub nearest_m: f64,
    /// The member nearest the junction: its path gives the line's direction.
    pub nearest: usize,
}

/// A room's noun and number as printed: "Room 105" is ("Room", "105", number).
pub(super) fn printed(name: &str) -> Option<(String, String, RoomNumber)> {
    let mut words = name.split_whitespace();
    let noun = words.next()?;
    let token = words.next()?;
    if words.next().is_some() || !noun.chars().all(char::is_alphabetic) {
        return None;
    }
    Some((
        noun.to_string(),
        token.to_string(),
        RoomNumber::parse_token(token)?,
    ))
}

/// Each numbered room's run group and rank, with the groups' nouns. A group is the rooms
/// of one noun, prefix and level (a range never spans levels: "Rooms 004 to 237" is true
/// down a way to the stairs, and useless), in key order; its rooms are ranked by number
/// (then place), and a number printed twice (namesakes on two wings) keeps its first room
/// only: the others make no run.
pub(super) fn room_ranks(
    plan: &FloorPlan,
    printed: &[Option<(String, String, RoomNumber)>],
) -> (Vec<Option<(usize, usize)>>, Vec<String>) {
    // (noun, prefix, level) -> [(number, place)]
    type Groups<'a> = std::collections::BTreeMap<(&'a str, &'a str, i64), Vec<(u32, usize)>>;
    let mut groups: Groups = Default::default();
    for (p, place) in plan.places.iter().enumerate() {
        let Some((noun, _, number)) = &printed[p] else {
            continue;
        };
        if place.is_major_destination() {
            continue;
        }
        let level = plan.nodes[place.node].level;
        groups
            .entry((noun.as_str(), number.prefix.as_str(), level))
            .or_default()
            .push((number.number, p));
    }
    let mut ranks = vec![None; plan.places.len()];
    let mut nouns = Vec::with_capacity(groups.len());
    for (g, ((noun, _, _), mut rooms)) in groups.into_iter().enumerate() {
        rooms.sort_unstable();
        rooms.dedup_by(|a, b| a.0 == b.0);
        for (rank, &(_, p)) in rooms.iter().enumerate() {
            ranks[p] = Some((g, rank));
        }
        nouns.push(noun.to_string());
    }
    (ranks, nouns)
}

/// The range lines for a board at `junction`, from the rooms in its reach. A room at the
/// junction itself, or one out of reach, lies down no way: it breaks a run, so that no
/// printed range holds it.
pub(super) fn range_lines(
    plan: &FloorPlan,
    junction: usize,
    facts: &super::PlaceFacts,
    nearby: &super::Nearby,
) -> Vec<RangeLine> {
    // (group, rank, place, distance, way), by group and rank.
    let mut rooms: Vec<RoomAt> = nearby
        .in_reach(junction)
        .zip(nearby.ways(plan, junction))
        .filter_map(|((d, p), way)| {
            let (group, rank) = facts.room_rank[p]?;
            Some((group, rank, p, d, way))
        })
        .collect();
    rooms.sort_unstable_by_key(|r| (r.0, r.1));
    let (mut lines, _) = runs(rooms, facts);
    lines.sort_by(|a, b| {
        a.nearest_m
            .total_cmp(&b.nearest_m)
            .then(a.text.cmp(&b.text))
    });
    lines
}

/// A room as runs are cut: (group, rank, place, distance, way out of the junction).
type RoomAt = (usize, usize, usize, f64, Option<usize>);

/// The runs of `rooms` (sorted by group and rank) that make range lines: the next ranks
/// of a group, all down the same way, at least [`MIN_RUN`] of them; and the rooms left in
/// no printed run.
fn runs(rooms: Vec<RoomAt>, facts: &super::PlaceFacts) -> (Vec<RangeLine>, Vec<usize>) {
    let mut lines = Vec::new();
    let mut left = Vec::new();
    let mut start = 0;
    while start < rooms.len() {
        let (group, _, _, _, way) = rooms[start];
        let mut end = start + 1;
        // A run: the next ranks of the group, all down the same way.
        while end < rooms.len()
            && rooms[end].0 == group
            && rooms[end].1 == rooms[end - 1].1 + 1
            && rooms[end].4 == way
        {
            end += 1;
        }
        let run = &rooms[start..end];
        if way.is_some() && run.len() >= MIN_RUN {
            let (nearest, nearest_m) = run
                .iter()
                .map(|r| (r.2, r.3))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .unwrap_or((run[0].2, run[0].3));
            let token = |p: usize| facts.printed[p].as_ref().map_or("", |t| t.1.as_str());
            lines.push(RangeLine {
                text: format!(
                    "{}s {} to {}",
                    facts.group_nouns[group],
                    token(run[0].2),
                    token(run[run.len() - 1].2)
                ),
                members: run.iter().map(|r| r.2).collect(),
                nearest_m,
                nearest,
            });
        } else {
            left.extend(run.iter().map(|r| r.2));
        }
        start = end;
    }
    (lines, left)
}

/// The lines that sign `members` (numbered rooms of one range a board before printed) at
/// `junction`, the next signed junction on their way ([`super::continuity`]): their runs
/// down one way from here as ranges, and the rooms left over (a run cut short where the
/// rooms part ways) for listing by name.
pub(super) fn carried_lines(
    plan: &FloorPlan,
    junction: usize,
    members: &[usize],
    facts: &super::PlaceFacts,
    nearby: &super::Nearby,
) -> (Vec<RangeLine>, Vec<usize>) {
    let mut rooms: Vec<RoomAt> = members
        .iter()
        .filter_map(|&p| {
            let (group, rank) = facts.room_rank[p]?;
            let d = nearby.distance_m(p, junction);
            let way = plan.first_edge_towards(junction, &nearby.field(p));
            Some((group, rank, p, d, way.filter(|_| d.is_finite() && d > 0.0)))
        })
        .collect();
    rooms.sort_unstable_by_key(|r| (r.0, r.1));
    runs(rooms, facts)
}

#[cfg(test)]
mod tests {
    use crate::floorplan::check::{check_cues, CueVerdict};
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;
    use crate::room_range::RoomRange;

    /// On generated buildings of seeds and sizes no rule here was tuned on, one and two
    /// levels: boards carry ranges, every room a printed range holds (as the floor plan
    /// reads the range) lies down one and the same way from the board's junction, and the
    /// cue's arrow agrees with that way.
    #[test]
    fn every_printed_range_holds_only_rooms_down_its_way() {
        let mut ranges_seen = 0;
        for (seed, levels) in [(11u64, 1usize), (12, 2), (13, 1), (14, 3)] {
            let value = generate(&GenerateOptions {
                seed,
                levels,
                junctions: 30 * levels,
                places_per_junction: 1.5,
                ..GenerateOptions::default()
            })
            .unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let verdicts = check_cues(&plan, &plan.signs);
            for (sign, cues) in plan.signs.iter().zip(&verdicts) {
                let anchor = plan.sign_anchor_node(sign).unwrap();
                for (cue, verdict) in cues {
                    let Some(range) = RoomRange::parse(&cue.place) else {
                        continue;
                    };
                    ranges_seen += 1;
                    assert_eq!(*verdict, CueVerdict::Agrees, "seed {seed}: {cue:?}");
                    let held = plan.places_in_range(&range);
                    assert!(
                        held.len() >= super::MIN_RUN,
                        "seed {seed}: {cue:?} {held:?}"
                    );
                    let ways: std::collections::BTreeSet<Option<usize>> = held
                        .iter()
                        .map(|&p| {
                            let d = plan.distances_to(&plan.places[p].access_nodes);
                            plan.first_edge_towards(anchor, &d)
                        })
                        .collect();
                    assert_eq!(
                        ways.len(),
                        1,
                        "seed {seed}: {cue:?} holds rooms down {ways:?}"
                    );
                    assert!(ways.iter().all(Option::is_some), "seed {seed}: {cue:?}");
                }
            }
        }
        assert!(
            ranges_seen >= 20,
            "{ranges_seen} range cues in four buildings"
        );
    }
}
