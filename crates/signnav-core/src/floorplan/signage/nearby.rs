//! What the boards of a building can name: each place's walking distances, searched only
//! as far as a board would list it (`SignageOptions::room_distance_m` for rooms and
//! departments, `major_distance_m` for major destinations, neither past
//! `max_distance_m`), kept by node: at each node, the places in reach.
//!
//! Bounded so that signing a building costs its nodes times what lies near each one, not
//! its junctions times its places: a field over the whole building per place and a scan
//! of every place at every junction took minutes on 60,000 nodes. Within its radius a
//! field is the whole field's (`paths`), so a board lists and points at the places in
//! reach exactly as before; what changes is only that a room beyond the radius is on no
//! board there (and ends a run of room numbers, as an unreachable room does).

use super::SignageOptions;
use crate::floorplan::{DistanceField, FloorPlan};

pub(super) struct Nearby {
    /// For each node: the places whose field reaches it, with their distances, by place.
    in_reach: Vec<Vec<(u32, f64)>>,
}

impl Nearby {
    /// The fields of every place of `plan`, calling `progress(done, of)` as the places
    /// are searched.
    pub(super) fn of(
        plan: &FloorPlan,
        options: &SignageOptions,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Self {
        let of = plan.places.len();
        let searches = plan.places.iter().enumerate().map(|(done, p)| {
            progress(done, of);
            let radius_m = if p.is_major_destination() {
                options.major_distance_m
            } else {
                options.room_distance_m
            };
            (
                p.access_nodes.as_slice(),
                radius_m.min(options.max_distance_m),
            )
        });
        let mut in_reach: Vec<Vec<(u32, f64)>> = vec![Vec::new(); plan.nodes.len()];
        // Places ascending, so each node's list is by place. A plan's places are bounded
        // far below u32::MAX by its size limits.
        for (p, field) in plan.distances_within(searches).enumerate() {
            let Ok(p) = u32::try_from(p) else { break };
            for (node, d) in field.iter() {
                in_reach[node].push((p, d));
            }
        }
        Nearby { in_reach }
    }

    /// The walking distance from `node` to place `p` (`f64::INFINITY` out of reach).
    pub(super) fn distance_m(&self, p: usize, node: usize) -> f64 {
        let Some(here) = self.in_reach.get(node) else {
            return f64::INFINITY;
        };
        here.binary_search_by_key(&p, |e| e.0 as usize)
            .map_or(f64::INFINITY, |i| here[i].1)
    }

    /// Place `p`'s distances, for the path from a junction in reach.
    pub(super) fn field(&self, p: usize) -> PlaceField<'_> {
        PlaceField { nearby: self, p }
    }

    /// The places in reach of `node`, with their distances, by place.
    pub(super) fn in_reach(&self, node: usize) -> impl Iterator<Item = (f64, usize)> + '_ {
        self.in_reach[node].iter().map(|&(p, d)| (d, p as usize))
    }

    /// The first edge of the cheapest path from `junction` to each place in its reach
    /// (in the order of [`Nearby::in_reach`]), as [`FloorPlan::first_edge_towards`] gives
    /// it: the neighbours' lists are walked beside the junction's, not searched per place.
    pub(super) fn ways(&self, plan: &FloorPlan, junction: usize) -> Vec<Option<usize>> {
        let here = &self.in_reach[junction];
        /// An edge out of the junction and the list of its end, read as `here` is.
        struct Out<'a> {
            cost_m: f64,
            id: i64,
            edge: usize,
            list: &'a [(u32, f64)],
            at: usize,
        }
        let mut outs: Vec<Out> = plan
            .outgoing_walkable(junction)
            .into_iter()
            .map(|e| Out {
                cost_m: plan.edges[e].cost_m,
                id: plan.edges[e].id,
                edge: e,
                list: self.in_reach[plan.edge_end(e)].as_slice(),
                at: 0,
            })
            .collect();
        here.iter()
            .map(|&(p, d)| {
                let mut best: Option<(f64, i64, usize)> = None;
                for out in outs.iter_mut() {
                    while out.at < out.list.len() && out.list[out.at].0 < p {
                        out.at += 1;
                    }
                    let there = match out.list.get(out.at) {
                        Some(&(q, dq)) if q == p => dq,
                        _ => f64::INFINITY,
                    };
                    let total = out.cost_m + there;
                    let better = best
                        .is_none_or(|(c, id, _)| total.total_cmp(&c).then(out.id.cmp(&id)).is_lt());
                    if better {
                        best = Some((total, out.id, out.edge));
                    }
                }
                if d == 0.0 || !d.is_finite() {
                    None
                } else {
                    best.map(|b| b.2)
                }
            })
            .collect()
    }
}

/// One place's distances as [`Nearby`] keeps them.
pub(super) struct PlaceField<'a> {
    nearby: &'a Nearby,
    p: usize,
}

impl DistanceField for PlaceField<'_> {
    fn at(&self, node: usize) -> f64 {
        self.nearby.distance_m(self.p, node)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;

    /// On generated buildings (seeds no rule was tuned on, one to three levels), with a
    /// radius that leaves some places out of reach: every node holds exactly the places
    /// within their radius, at the whole field's distance, and the ways walked beside the
    /// neighbours' lists are [`FloorPlan::first_edge_towards`] on the whole field.
    #[test]
    fn what_a_junction_reaches_is_the_whole_fields_within_the_radii() {
        for seed in [970_001u64, 970_002, 970_003] {
            let mut options = GenerateOptions::mixed(seed);
            options.junctions = options.junctions.min(120);
            let value = generate(&options).unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let signage = SignageOptions {
                room_distance_m: 60.0,
                major_distance_m: 150.0,
                ..SignageOptions::default()
            };
            let nearby = Nearby::of(&plan, &signage, &mut |_, _| {});
            let whole: Vec<Vec<f64>> = plan
                .places
                .iter()
                .map(|p| plan.distances_to(&p.access_nodes))
                .collect();
            let (mut in_reach, mut out_of_reach) = (0, 0);
            for node in plan.route_nodes() {
                let listed: Vec<(f64, usize)> = nearby.in_reach(node).collect();
                let ways = nearby.ways(&plan, node);
                assert_eq!(ways.len(), listed.len());
                for (p, field) in whole.iter().enumerate() {
                    let radius = if plan.places[p].is_major_destination() {
                        150.0
                    } else {
                        60.0
                    };
                    let entry = listed.iter().position(|e| e.1 == p);
                    if field[node] <= radius {
                        in_reach += 1;
                        let i = entry.expect("a place within its radius is in reach");
                        assert_eq!(listed[i].0.to_bits(), field[node].to_bits());
                        assert_eq!(ways[i], plan.first_edge_towards(node, field), "seed {seed}");
                        assert_eq!(
                            plan.path_bearing_deg(node, &nearby.field(p)),
                            plan.path_bearing_deg(node, field)
                        );
                    } else {
                        out_of_reach += 1;
                        assert!(entry.is_none());
                        assert_eq!(nearby.distance_m(p, node), f64::INFINITY);
                    }
                }
            }
            assert!(
                in_reach > 100 && out_of_reach > 100,
                "{in_reach} / {out_of_reach}"
            );
        }
    }

    /// A board lists no room or department (by name or in a range) farther than
    /// `room_distance_m` walking from its junction, and still lists the major
    /// destinations beyond it.
    #[test]
    fn boards_list_rooms_only_within_the_room_distance() {
        let (mut rooms, mut far_majors) = (0, 0);
        for seed in [970_011u64, 970_012, 970_013] {
            let mut options = GenerateOptions::mixed(seed);
            options.junctions = options.junctions.clamp(60, 150);
            let value = generate(&options).unwrap();
            let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
            let room_distance_m = 70.0;
            let signage = SignageOptions {
                room_distance_m,
                ..SignageOptions::default()
            };
            for sign in super::super::generate_signs(&plan, &signage) {
                let Some(junction) = plan.node_index(sign.junction_id) else {
                    panic!("a board at no node: {sign:?}")
                };
                for cue in &sign.cues {
                    let doors = plan.cue_target_nodes(&cue.place).unwrap_or_default();
                    let d = plan.distances_to(&doors)[junction];
                    let major = crate::room_range::RoomRange::parse(&cue.place).is_none()
                        && plan
                            .find_place(&cue.place)
                            .is_some_and(|(p, _)| plan.places[p].is_major_destination());
                    if major {
                        far_majors += usize::from(d > room_distance_m);
                    } else {
                        rooms += 1;
                        assert!(d <= room_distance_m + 1e-9, "seed {seed}: {cue:?} at {d} m");
                    }
                }
            }
        }
        assert!(
            rooms > 100 && far_majors > 20,
            "{rooms} rooms, {far_majors} far majors"
        );
    }
}
