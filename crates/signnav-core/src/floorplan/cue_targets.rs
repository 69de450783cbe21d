//! Where a cue's text points on the floor plan: the place it names, or, for a range of
//! room numbers ("2-224 to 2-260"), every room of the plan whose number the range holds.
//! The belief weighs a cue by the path towards these doors; the navigator follows a cue
//! whose targets include its goal.

use super::FloorPlan;
use crate::room_range::{RoomNumber, RoomRange};

impl FloorPlan {
    /// The room number of place `p`, from its name or an alias ("Room 2-241", "2-241").
    pub fn room_number(&self, p: usize) -> Option<RoomNumber> {
        let place = self.places.get(p)?;
        std::iter::once(&place.name)
            .chain(&place.aliases)
            .find_map(|n| RoomNumber::in_name(n))
    }

    /// The places a range holds, in index order: those whose room number it holds and,
    /// where the range has a noun ("Rooms", "Wards"), whose name is of that noun or a
    /// bare number ("Exit 11" is no room of "Rooms 5 to 120").
    pub fn places_in_range(&self, range: &RoomRange) -> Vec<usize> {
        (0..self.places.len())
            .filter(|&p| self.range_holds_place(range, p))
            .collect()
    }

    fn range_holds_place(&self, range: &RoomRange, p: usize) -> bool {
        let Some(place) = self.places.get(p) else {
            return false;
        };
        std::iter::once(&place.name)
            .chain(&place.aliases)
            .any(|name| {
                RoomNumber::in_name(name).is_some_and(|r| range.holds(&r))
                    && range
                        .noun
                        .as_deref()
                        .is_none_or(|noun| noun_fits(noun, name))
            })
    }

    /// The doors (access nodes, sorted) a cue's text points to: every room of a range
    /// it names, else the place it names; `None` when it names nothing of this plan.
    pub fn cue_target_nodes(&self, text: &str) -> Option<Vec<usize>> {
        let places = match RoomRange::parse(text) {
            Some(range) => self.places_in_range(&range),
            None => vec![self.find_place(text)?.0],
        };
        let nodes = self.access_nodes_of(&places);
        (!nodes.is_empty()).then_some(nodes)
    }

    /// The access nodes of `places`, sorted, each once.
    pub fn access_nodes_of(&self, places: &[usize]) -> Vec<usize> {
        let mut nodes: Vec<usize> = places
            .iter()
            .filter_map(|&p| self.places.get(p))
            .flat_map(|p| p.access_nodes.iter().copied())
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    }

    /// Whether a cue's text names `place`: the place itself (fuzzily, as `find_place`),
    /// or a range that holds its room number.
    pub fn cue_names_place(&self, text: &str, place: usize) -> bool {
        match RoomRange::parse(text) {
            Some(range) => self.range_holds_place(&range, place),
            None => self.find_place(text).map(|(p, _)| p) == Some(place),
        }
    }
}

/// Whether a place name is of a range's noun: its words before the number include the
/// noun's singular ("Room", "Classroom" for "Rooms"; "Ward" for "Wards"), or there are none.
pub(crate) fn noun_fits(noun: &str, name: &str) -> bool {
    let singular = |w: &str| w.to_lowercase().trim_end_matches('s').to_string();
    let want = singular(noun);
    let words: Vec<&str> = name.split_whitespace().collect();
    let before = &words[..words.len().saturating_sub(1)];
    before.is_empty() || before.iter().any(|w| singular(w).ends_with(&want))
}

#[cfg(test)]
mod tests {
    use crate::floorplan::generate::{generate, GenerateOptions};
    use crate::floorplan::parse_floor_plan;
    use crate::room_range::RoomRange;

    /// On a generated building (rooms "Room 101", "Room 102", ...), a range over a
    /// floor's rooms points to exactly their doors and names each of them; a place's own
    /// name still names it, and a range of another floor names none.
    #[test]
    fn a_range_points_to_every_room_it_holds_and_names_each_of_them() {
        let value = generate(&GenerateOptions {
            seed: 3,
            places_per_junction: 2.0,
            ..GenerateOptions::default()
        })
        .unwrap();
        let plan = parse_floor_plan(&value.to_string(), "generated").unwrap();
        let mut rooms: Vec<(u32, usize)> = (0..plan.places.len())
            .filter(|&p| plan.places[p].name.starts_with("Room "))
            .filter_map(|p| plan.room_number(p).map(|r| (r.number, p)))
            .filter(|(_, p)| !plan.places[*p].access_nodes.is_empty())
            .collect();
        rooms.sort_unstable();
        assert!(rooms.len() >= 3, "{rooms:?}");
        let (lo, hi) = (rooms[0].0, rooms[rooms.len() - 2].0);
        let token = |p: usize| {
            plan.places[p]
                .name
                .split_whitespace()
                .last()
                .unwrap()
                .to_string()
        };
        let text = format!(
            "Rooms {} to {}",
            token(rooms[0].1),
            token(rooms[rooms.len() - 2].1)
        );
        let range = RoomRange::parse(&text).unwrap_or_else(|| panic!("{text}"));
        let held = plan.places_in_range(&range);
        let want: Vec<usize> = {
            let mut v: Vec<usize> = rooms
                .iter()
                .filter(|(n, _)| (lo..=hi).contains(n))
                .map(|(_, p)| *p)
                .collect();
            v.sort_unstable();
            v
        };
        assert_eq!(held, want);
        let mut doors: Vec<usize> = held
            .iter()
            .flat_map(|&p| plan.places[p].access_nodes.clone())
            .collect();
        doors.sort_unstable();
        doors.dedup();
        assert_eq!(plan.cue_target_nodes(&text), Some(doors));
        let (first, last) = (rooms[0].1, rooms[rooms.len() - 1].1);
        assert!(plan.cue_names_place(&text, first));
        assert!(!plan.cue_names_place(&text, last) || rooms[rooms.len() - 1].0 == hi);
        assert!(plan.cue_names_place(&plan.places[last].name.clone(), last));
        assert_eq!(plan.cue_target_nodes("Rooms 9901 to 9950"), None);
        // An exit numbered inside the range is no room of it.
        let exit = (0..plan.places.len()).find(|&p| plan.places[p].name.starts_with("Exit "));
        if let Some(exit) = exit {
            assert!(!plan.cue_names_place("Rooms 10 to 9999", exit));
        }
    }
}
