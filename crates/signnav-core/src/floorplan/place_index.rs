//! The plan's places indexed by name and room number, for questions asked once per
//! board: checking a building's thousands of boards resolved each cue's name by scanning
//! every place (fuzzily) and each range by parsing every room's number, so loading a
//! 5,000-junction building took seconds per thousand boards.
//!
//! Every answer is the one [`FloorPlan::find_place`], [`FloorPlan::places_in_range`] and
//! [`FloorPlan::namesake_access_nodes`] give: a name read exactly (as names compare) is
//! looked up, anything else falls back to the fuzzy scan.

use super::cue_targets::noun_fits;
use super::FloorPlan;
use crate::cue::normalize_place_name;
use crate::room_range::{RoomNumber, RoomRange};
use std::collections::HashMap;

pub struct PlaceIndex<'a> {
    plan: &'a FloorPlan,
    /// A name or alias as names compare -> the first place (in index order) bearing it.
    first_named: HashMap<String, usize>,
    /// A place's name as names compare -> the places of that name, ascending.
    namesakes: HashMap<String, Vec<usize>>,
    /// A room number's prefix -> (number, place, the name it is in), by number.
    numbered: HashMap<String, Vec<(u32, usize, &'a str)>>,
}

impl<'a> PlaceIndex<'a> {
    pub fn of(plan: &'a FloorPlan) -> Self {
        let mut first_named: HashMap<String, usize> = HashMap::new();
        let mut namesakes: HashMap<String, Vec<usize>> = HashMap::new();
        let mut numbered: HashMap<String, Vec<(u32, usize, &'a str)>> = HashMap::new();
        for (p, place) in plan.places.iter().enumerate() {
            namesakes
                .entry(normalize_place_name(&place.name))
                .or_default()
                .push(p);
            for name in std::iter::once(&place.name).chain(&place.aliases) {
                let key = normalize_place_name(name);
                if !key.is_empty() {
                    first_named.entry(key).or_insert(p);
                }
                if let Some(room) = RoomNumber::in_name(name) {
                    numbered
                        .entry(room.prefix)
                        .or_default()
                        .push((room.number, p, name.as_str()));
                }
            }
        }
        for rooms in numbered.values_mut() {
            rooms.sort_by_key(|&(number, p, _)| (number, p));
        }
        PlaceIndex {
            plan,
            first_named,
            namesakes,
            numbered,
        }
    }

    /// [`FloorPlan::find_place`]: an exact name (similarity 1, which no other name beats
    /// and the first place holding wins) is looked up; any other reading is scanned for.
    pub fn find_place(&self, name: &str) -> Option<(usize, f64)> {
        match self.first_named.get(&normalize_place_name(name)) {
            Some(&p) => Some((p, 1.0)),
            None => self.plan.find_place(name),
        }
    }

    /// [`FloorPlan::namesake_access_nodes`].
    pub fn namesake_access_nodes(&self, place: usize) -> Vec<usize> {
        let Some(wanted) = self.plan.places.get(place) else {
            return Vec::new();
        };
        self.namesakes
            .get(&normalize_place_name(&wanted.name))
            .map_or_else(Vec::new, |places| self.plan.access_nodes_of(places))
    }

    /// [`FloorPlan::places_in_range`], in index order.
    pub fn places_in_range(&self, range: &RoomRange) -> Vec<usize> {
        let Some(rooms) = self.numbered.get(&range.from.prefix) else {
            return Vec::new();
        };
        if range.from.number > range.to.number {
            return Vec::new();
        }
        let start = rooms.partition_point(|r| r.0 < range.from.number);
        let mut held: Vec<usize> = rooms[start..]
            .iter()
            .take_while(|r| r.0 <= range.to.number)
            .filter(|r| {
                range
                    .noun
                    .as_deref()
                    .is_none_or(|noun| noun_fits(noun, r.2))
            })
            .map(|r| r.1)
            .collect();
        held.sort_unstable();
        held.dedup();
        held
    }

    /// [`FloorPlan::cue_target_nodes`].
    pub fn cue_target_nodes(&self, text: &str) -> Option<Vec<usize>> {
        let places = match RoomRange::parse(text) {
            Some(range) => self.places_in_range(&range),
            None => vec![self.find_place(text)?.0],
        };
        let nodes = self.plan.access_nodes_of(&places);
        (!nodes.is_empty()).then_some(nodes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;
    use proptest::prelude::*;

    fn building(seed: u64) -> FloorPlan {
        let mut options = GenerateOptions::mixed(seed);
        options.junctions = options.junctions.min(200);
        let value = generate(&options).unwrap();
        parse_floor_plan(&value.to_string(), "generated").unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

        /// Whatever is asked (a place's name, a misreading of it, a range of numbers of
        /// any width, or noise), the index answers as the plan's own scans do.
        #[test]
        fn the_index_answers_as_the_scans_do(
            seed in 980_000u64..980_100,
            pick in 0usize..10_000,
            edit in 0usize..4,
            other in 0usize..10_000,
            noise in "[A-Za-z0-9 ]{0,12}",
        ) {
            let plan = building(seed);
            let index = PlaceIndex::of(&plan);
            let place = &plan.places[pick % plan.places.len()];
            let name = place.name.clone();
            let asked = match edit {
                0 => name.clone(),
                1 => name.to_lowercase(),
                2 => name.chars().skip(1).collect(),
                _ => noise.clone(),
            };
            prop_assert_eq!(index.find_place(&asked).map(|f| f.0), plan.find_place(&asked).map(|f| f.0));
            let p = pick % plan.places.len();
            prop_assert_eq!(index.namesake_access_nodes(p), plan.namesake_access_nodes(p));
            // A range from this place's number to another's (any width, any prefix).
            let token = |n: &str| n.split_whitespace().last().unwrap_or("").to_string();
            let to = token(&plan.places[other % plan.places.len()].name);
            let noun = name.split_whitespace().next().unwrap_or("Room");
            for text in [format!("{noun}s {} to {to}", token(&name)), format!("{} to {to}", token(&name))] {
                if let Some(range) = RoomRange::parse(&text) {
                    prop_assert_eq!(index.places_in_range(&range), plan.places_in_range(&range));
                }
                prop_assert_eq!(index.cue_target_nodes(&text), plan.cue_target_nodes(&text));
            }
            prop_assert_eq!(index.cue_target_nodes(&noise), plan.cue_target_nodes(&noise));
        }
    }
}
