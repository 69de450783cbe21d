//! Continuity, the first rule of wayfinding signage: a destination signed at one decision
//! point is signed at every signed decision point after it on the way there, until the
//! walker arrives. A board that lists "Radiology" sends a visitor along a corridor; if the
//! next board does not name Radiology, the visitor is lost at the one place the signage
//! led them to. Boards are first chosen each on its own (nearest first, by tier,
//! [`super::lines`]); this carries every line along its route to the next signed
//! junction and on from there, so a chain of boards, once begun, runs to the goal.
//!
//! A carried line takes a line of its own on the board, beyond `places_per_sign` up to
//! `max_lines`: where more chains cross one junction than a board holds, the lines carried
//! first (the nearest boards' lines, in the order the junctions are listed) are kept. A
//! range is carried as its rooms: at the next board they are cut anew into the runs that
//! lie down one way from there, and a room left in no run is carried by name.

use super::{Line, Nearby, PlaceFacts};
use crate::floorplan::FloorPlan;
use std::collections::{BTreeMap, VecDeque};

/// Carries the lines of the boards at `signed` (route-node indices, with `lines[i]` the
/// lines of `signed[i]`) along their routes, so that each signed junction on the way to a
/// listed place lists it too.
pub(super) fn carry_on(
    plan: &FloorPlan,
    signed: &[usize],
    lines: &mut [Vec<Line>],
    (nearby, facts): (&Nearby, &PlaceFacts),
    max_lines: usize,
) {
    let board_of: BTreeMap<usize, usize> =
        signed.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    // A place is carried as itself; a range as its rooms, cut anew at the next board
    // into the runs that lie down one way from there ([`super::ranges::carried_lines`]):
    // a range carried whole past where its rooms part ways would point half of them
    // wrong, and one not carried at all left a far room signed at the first board only.
    let mut work: VecDeque<(usize, Carried)> = lines
        .iter()
        .enumerate()
        .flat_map(|(i, ls)| {
            ls.iter().map(move |l| match l {
                Line::Place(p) => (i, Carried::Place(*p)),
                Line::Range(r) => (i, Carried::Rooms(r.members.clone())),
            })
        })
        .collect();
    // Every carry adds a line to a board, and a board takes at most `max_lines`: the
    // work is bounded by the boards' room, whatever the plan.
    while let Some((i, carried)) = work.pop_front() {
        match carried {
            Carried::Place(p) => {
                let Some(next) = next_signed(plan, signed[i], p, nearby, &board_of) else {
                    continue;
                };
                if holds(&lines[next], p, facts) || lines[next].len() >= max_lines {
                    continue;
                }
                lines[next].push(Line::Place(p));
                work.push_back((next, Carried::Place(p)));
            }
            Carried::Rooms(members) => {
                let mut by_next: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
                for &m in &members {
                    if let Some(next) = next_signed(plan, signed[i], m, nearby, &board_of) {
                        if !holds(&lines[next], m, facts) {
                            by_next.entry(next).or_default().push(m);
                        }
                    }
                }
                for (next, rooms) in by_next {
                    let (ranges, by_name) =
                        super::ranges::carried_lines(plan, signed[next], &rooms, facts, nearby);
                    for r in ranges {
                        if lines[next].len() >= max_lines {
                            break;
                        }
                        work.push_back((next, Carried::Rooms(r.members.clone())));
                        lines[next].push(Line::Range(r));
                    }
                    for p in by_name {
                        if lines[next].len() >= max_lines {
                            break;
                        }
                        lines[next].push(Line::Place(p));
                        work.push_back((next, Carried::Place(p)));
                    }
                }
            }
        }
    }
}

/// What a board's line carries to the next signed junction: a place, or the rooms of a
/// range.
enum Carried {
    Place(usize),
    Rooms(Vec<usize>),
}

/// The next signed junction on the cheapest way from `from` to place `p`,
/// `None` when the way reaches the place (or leaves the place's field) first.
fn next_signed(
    plan: &FloorPlan,
    from: usize,
    p: usize,
    nearby: &Nearby,
    board_of: &BTreeMap<usize, usize>,
) -> Option<usize> {
    let field = nearby.field(p);
    let mut node = from;
    // A cheapest path visits each node at most once.
    for _ in 0..plan.nodes.len() {
        if nearby.distance_m(p, node) == 0.0 {
            return None;
        }
        let edge = plan.first_edge_towards(node, &field)?;
        node = plan.edge_end(edge);
        if let Some(&b) = board_of.get(&node) {
            return Some(b);
        }
    }
    None
}

/// Whether a board's lines already sign place `p`: by its name (or a place of the same
/// name), or in a range holding it.
fn holds(board: &[Line], p: usize, facts: &PlaceFacts) -> bool {
    board.iter().any(|l| match l {
        Line::Place(q) => *q == p || facts.normalized[*q] == facts.normalized[p],
        Line::Range(r) => r.members.contains(&p),
    })
}

#[cfg(test)]
mod tests {
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::signage::{generate_signs, GeneratedSign, SignageOptions};
    use crate::floorplan::{parse_floor_plan, FloorPlan};
    use std::collections::BTreeMap;

    type Boards<'a> = BTreeMap<usize, Vec<&'a crate::cue::Cue>>;

    /// The cues of every board, by the route node of its junction.
    fn boards_by_junction<'a>(plan: &FloorPlan, signs: &'a [GeneratedSign]) -> Boards<'a> {
        let mut by_junction: Boards = BTreeMap::new();
        for s in signs {
            if let Some(j) = plan.node_index(s.junction_id) {
                by_junction.entry(j).or_default().extend(s.cues.iter());
            }
        }
        by_junction
    }

    /// Whether the boards at junction `k` sign place `p` by no cue while they have room
    /// for another line: a broken link of a chain.
    fn unsigned_with_room(
        plan: &FloorPlan,
        signs: &[GeneratedSign],
        boards: &Boards,
        (k, p): (usize, usize),
        max_lines: usize,
    ) -> bool {
        let signed = boards[&k].iter().any(|c| plan.cue_names_place(&c.place, p));
        let room = signs
            .iter()
            .filter(|s| plan.node_index(s.junction_id) == Some(k))
            .all(|s| s.cues.len() < max_lines);
        !signed && room
    }

    /// The next signed junction on the cheapest way from `j` to the place whose distances
    /// are `field`, `None` where the way reaches the place first.
    fn next_board(plan: &FloorPlan, j: usize, field: &[f64], boards: &Boards) -> Option<usize> {
        let mut node = j;
        for _ in 0..plan.nodes.len() {
            node = plan.edge_end(plan.first_edge_towards(node, field)?);
            if field[node] == 0.0 {
                return None;
            }
            if boards.contains_key(&node) {
                return Some(node);
            }
        }
        None
    }

    /// Boards that name a place by name whose next signed junction on the way there
    /// does not sign it (by name or in a range), where that junction's boards have room
    /// to spare; and how many such links there are in all.
    fn broken_links(plan: &FloorPlan, options: &SignageOptions) -> (usize, usize) {
        let signs = generate_signs(plan, options);
        let by_junction = boards_by_junction(plan, &signs);
        let max_lines = options.places_per_sign.max(options.directory_lines);
        let (mut links, mut broken) = (0, 0);
        for (&j, cues) in &by_junction {
            for cue in cues.iter().filter(|c| !c.dir.is_locational()) {
                let Some((p, _)) = plan.find_place(&cue.place) else {
                    continue; // a range: cut anew at each board
                };
                if crate::room_range::RoomRange::parse(&cue.place).is_some() {
                    continue;
                }
                let field = plan.distances_to(&plan.namesake_access_nodes(p));
                let Some(k) = next_board(plan, j, &field, &by_junction) else {
                    continue;
                };
                links += 1;
                if unsigned_with_room(plan, &signs, &by_junction, (k, p), max_lines) {
                    broken += 1;
                }
            }
        }
        (links, broken)
    }

    /// On generated buildings no rule was tuned on: with continuity every board's place
    /// is signed again at the next signed junction on its way, where that junction's
    /// boards have room; without it, chains break (the test can fail).
    #[test]
    fn a_place_signed_once_is_signed_at_every_board_on_the_way_there() {
        let mut broken_without = 0;
        for seed in [971_001u64, 971_002, 971_003, 971_004] {
            let mut generate_options = GenerateOptions::mixed(seed);
            generate_options.junctions = generate_options.junctions.min(150);
            let value = generate(&generate_options).unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let (links, broken) = broken_links(&plan, &SignageOptions::default());
            assert!(links > 0, "seed {seed}: no chain of boards");
            assert_eq!(broken, 0, "seed {seed}: {broken} of {links} links broken");
            let off = SignageOptions {
                continuity: false,
                ..SignageOptions::default()
            };
            broken_without += broken_links(&plan, &off).1;
        }
        assert!(broken_without > 0, "boards chose alike without continuity");
    }

    /// Rooms held by a range on one board whose next signed junction on the way there
    /// signs them by no cue (a range holding them, or their name) where that junction's
    /// boards have room; and how many such links there are.
    fn broken_range_links(plan: &FloorPlan, options: &SignageOptions) -> (usize, usize) {
        let signs = generate_signs(plan, options);
        let by_junction = boards_by_junction(plan, &signs);
        let max_lines = options.places_per_sign.max(options.directory_lines);
        let (mut links, mut broken) = (0, 0);
        for (&j, cues) in &by_junction {
            for cue in cues.iter().filter(|c| !c.dir.is_locational()) {
                let Some(range) = crate::room_range::RoomRange::parse(&cue.place) else {
                    continue;
                };
                for p in plan.places_in_range(&range) {
                    let field = plan.distances_to(&plan.places[p].access_nodes);
                    let Some(k) = next_board(plan, j, &field, &by_junction) else {
                        continue;
                    };
                    links += 1;
                    if unsigned_with_room(plan, &signs, &by_junction, (k, p), max_lines) {
                        broken += 1;
                    }
                }
            }
        }
        (links, broken)
    }

    /// A range is a chain's start too: every room a board's range holds is signed again
    /// (by a range cut anew there, or by name) at the next signed junction on its way,
    /// where that junction's boards have room. Before ranges were carried, a far room was
    /// signed at the first board only (the test can fail: see the count without).
    #[test]
    fn a_room_in_a_signed_range_is_signed_at_the_next_board_on_its_way() {
        let (mut links, mut broken) = (0, 0);
        for seed in [972_001u64, 972_002, 972_003, 972_004] {
            let mut generate_options = GenerateOptions::mixed(seed);
            generate_options.junctions = generate_options.junctions.min(150);
            let value = generate(&generate_options).unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let (l, b) = broken_range_links(&plan, &SignageOptions::default());
            links += l;
            broken += b;
        }
        assert!(links >= 20, "{links} links from ranges to the next board");
        assert_eq!(broken, 0, "{broken} of {links} range links broken");
    }
}
