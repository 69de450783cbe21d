//! Zones: how a building signs a place that is far from where a visitor stands. Boards
//! list what lies near them (departments within `department_distance_m`, rooms by range)
//! and the building's parts from anywhere (wings, towers, entrances: areas, as major
//! destinations). A place far from both is signed nowhere a visitor starts. Real
//! buildings answer with a directory at the entrance of each part: "Tower B: Cardiology,
//! Radiology, Rooms 201 to 240", with arrows. So here every area's **hub** (the decision
//! point where its way in leaves the corridors: the nearest junction of its level) is
//! always signed, and its boards list first the places of its **zone** (the places of
//! that level nearer to this hub than to any other, within `room_distance_m`), rooms as
//! number ranges, then what any board there lists. Continuity ([`super::continuity`])
//! carries each zone line on along its way, so a visitor who walks to a wing (signed from
//! anywhere) and does not find the goal there tries the next one.
//!
//! Lift and stairs landings are not hubs: their boards are the levels' directory
//! ([`super::directory`]).

use super::ranges::{self, RangeLine};
use super::{is_landing, Line, Nearby, PlaceFacts};
use crate::floorplan::FloorPlan;
use std::collections::BTreeMap;

/// Lines of a hub's board that its zone may take, at most: the rest is what the
/// junction's boards list anyway (the nearest places, the wings), so a hub is not a
/// dead end of every other chain.
const ZONE_LINES: usize = 12;

/// The hubs of `plan` (route-node indices of the junctions where an area's way in
/// leaves the corridors) with the places of each one's zone, nearest first, with their
/// walking distances from the hub.
pub(super) fn zones(
    plan: &FloorPlan,
    candidates: &[usize],
    nearby: &Nearby,
) -> BTreeMap<usize, Vec<(f64, usize)>> {
    // The hub of each area: the nearest decision point of its level (ties by node).
    let mut hub_of: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for &j in candidates {
        for (d, p) in nearby.in_reach(j) {
            let place = &plan.places[p];
            let level_of = |n: usize| plan.nodes[n].level;
            if !place.is_area()
                || is_landing(place)
                || !d.is_finite()
                || place
                    .access_nodes
                    .iter()
                    .all(|&a| level_of(a) != level_of(j))
            {
                continue;
            }
            let better = hub_of
                .get(&p)
                .is_none_or(|&(best, at)| d.total_cmp(&best).then(j.cmp(&at)).is_lt());
            if better {
                hub_of.insert(p, (d, j));
            }
        }
    }
    let hubs: Vec<usize> = {
        let mut h: Vec<usize> = hub_of.values().map(|&(_, j)| j).collect();
        h.sort_unstable();
        h.dedup();
        h
    };
    let mut members: BTreeMap<usize, Vec<(f64, usize)>> =
        hubs.iter().map(|&h| (h, Vec::new())).collect();
    for (p, place) in plan.places.iter().enumerate() {
        if place.is_area() || place.is_major_destination() {
            continue;
        }
        let level = place.access_nodes.first().map(|&a| plan.nodes[a].level);
        let nearest = hubs
            .iter()
            .filter(|&&h| Some(plan.nodes[h].level) == level)
            .map(|&h| (nearby.distance_m(p, h), h))
            .filter(|(d, _)| d.is_finite() && *d > 0.0)
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let Some((d, h)) = nearest {
            if let Some(list) = members.get_mut(&h) {
                list.push((d, p));
            }
        }
    }
    for list in members.values_mut() {
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }
    members
}

/// The lines of a board at `hub`: its zone's places (rooms as the runs that lie down one
/// way from here, the rest by name), nearest first, up to [`ZONE_LINES`]; then the lines
/// `own` a board there lists anyway that are not of the zone, up to `capacity` in all.
pub(super) fn hub_lines(
    plan: &FloorPlan,
    hub: usize,
    zone: &[(f64, usize)],
    own: Vec<Line>,
    (nearby, facts): (&Nearby, &PlaceFacts),
    capacity: usize,
) -> Vec<Line> {
    let rooms: Vec<usize> = zone
        .iter()
        .map(|&(_, p)| p)
        .filter(|&p| facts.room_rank[p].is_some())
        .collect();
    let (range_lines, left): (Vec<RangeLine>, Vec<usize>) =
        ranges::carried_lines(plan, hub, &rooms, facts, nearby);
    let in_range: std::collections::BTreeSet<usize> = range_lines
        .iter()
        .flat_map(|r| r.members.iter().copied())
        .collect();
    // (distance, line) for the zone, nearest first.
    let mut zone_lines: Vec<(f64, Line)> = range_lines
        .into_iter()
        .map(|r| (r.nearest_m, Line::Range(r)))
        .collect();
    zone_lines.extend(
        zone.iter()
            .filter(|&&(_, p)| !in_range.contains(&p))
            .filter(|&&(_, p)| facts.room_rank[p].is_none() || left.contains(&p))
            .map(|&(d, p)| (d, Line::Place(p))),
    );
    zone_lines.sort_by(|a, b| a.0.total_cmp(&b.0));
    zone_lines.truncate(ZONE_LINES.min(capacity));
    let zoned: std::collections::BTreeSet<usize> = zone_lines
        .iter()
        .flat_map(|(_, l)| match l {
            Line::Place(p) => vec![*p],
            Line::Range(r) => r.members.clone(),
        })
        .collect();
    let mut out: Vec<Line> = zone_lines.into_iter().map(|(_, l)| l).collect();
    for line in own {
        if out.len() >= capacity {
            break;
        }
        let overlaps = match &line {
            Line::Place(p) => zoned.contains(p),
            Line::Range(r) => r.members.iter().any(|m| zoned.contains(m)),
        };
        if !overlaps {
            out.push(line);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::floorplan::check::{check_cues, CueVerdict};
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::{parse_floor_plan, FloorPlan};

    /// Each department's hub, worked out here from the whole fields: the nearest
    /// decision point of an area of its level (not a landing), as (hub, the department's
    /// distance from it, the department).
    fn departments_by_hub(plan: &FloorPlan) -> Vec<(usize, f64, usize)> {
        let junction = |n: usize| {
            plan.walkable_degree(n) >= 3
                && plan
                    .outgoing_walkable(n)
                    .into_iter()
                    .all(|e| plan.nodes[plan.edge_end(e)].level == plan.nodes[n].level)
        };
        let mut hubs: Vec<usize> = Vec::new();
        for area in plan
            .places
            .iter()
            .filter(|p| p.is_area() && !super::is_landing(p))
        {
            let level = plan.nodes[area.node].level;
            let field = plan.distances_to(&area.access_nodes);
            let hub = plan
                .route_nodes()
                .filter(|&n| junction(n) && plan.nodes[n].level == level && field[n].is_finite())
                .min_by(|&a, &b| field[a].total_cmp(&field[b]).then(a.cmp(&b)));
            hubs.extend(hub);
        }
        hubs.sort_unstable();
        hubs.dedup();
        let mut out = Vec::new();
        for (p, place) in plan.places.iter().enumerate() {
            if !place.is_department() {
                continue;
            }
            let field = plan.distances_to(&place.access_nodes);
            let nearest = hubs
                .iter()
                .filter(|&&h| plan.nodes[h].level == plan.nodes[place.node].level)
                .map(|&h| (field[h], h))
                .filter(|(d, _)| d.is_finite() && *d > 0.0 && *d <= super::super::ROOM_DISTANCE_M)
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            if let Some((d, h)) = nearest {
                out.push((h, d, p));
            }
        }
        out
    }

    /// On generated buildings (seeds no rule was tuned on): the boards at the way into
    /// each wing, entrance or other area name the nearest departments of its zone, the
    /// arrow agreeing with the floor plan's way (`map check`'s rule); without zone
    /// directories a tenth or more of them are on no board there (crowded off by the
    /// wings and room ranges every board lists), so the test can fail.
    #[test]
    fn the_way_into_each_area_signs_its_zone() {
        let (mut checked, mut missing_without) = (0, 0);
        for seed in 974_001u64..974_009 {
            let mut options = GenerateOptions::mixed(seed);
            options.junctions = options.junctions.clamp(100, 300);
            options.near_names = true;
            let with_zones = |on: bool| {
                let value = generate(&GenerateOptions {
                    zone_directories: on,
                    ..options.clone()
                })
                .unwrap();
                parse_floor_plan(&value.to_string(), "generated").unwrap()
            };
            let (plan, plain) = (with_zones(true), with_zones(false));
            let verdicts = check_cues(&plan, &plan.signs);
            let mut by_hub: Vec<(usize, f64, usize)> = departments_by_hub(&plan);
            by_hub.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut rank = 0;
            for (i, &(hub, d, p)) in by_hub.iter().enumerate() {
                rank = if i > 0 && by_hub[i - 1].0 == hub {
                    rank + 1
                } else {
                    0
                };
                // The zone's four nearest departments: a zone's room ranges and nearer
                // departments cannot crowd them off the board.
                if rank >= 4 {
                    continue;
                }
                let names = |plan: &FloorPlan, agreeing: bool| {
                    plan.signs.iter().enumerate().any(|(s, sign)| {
                        plan.sign_anchor_node(sign) == Some(hub)
                            && sign.cues.iter().enumerate().any(|(c, cue)| {
                                plan.cue_names_place(&cue.place, p)
                                    && !cue.dir.is_locational()
                                    && (!agreeing || verdicts[s][c].1 == CueVerdict::Agrees)
                            })
                    })
                };
                checked += 1;
                assert!(
                    names(&plan, true),
                    "seed {seed}: {} ({d:.0} m) is not signed at its hub {}",
                    plan.places[p].name,
                    plan.nodes[hub].id
                );
                missing_without += usize::from(!names(&plain, false));
            }
        }
        assert!(checked >= 20, "{checked} departments checked");
        assert!(
            missing_without * 10 >= checked,
            "without zones {missing_without} of {checked} were missing there"
        );
    }
}
