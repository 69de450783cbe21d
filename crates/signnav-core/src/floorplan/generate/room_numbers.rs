//! Room numbers that follow the corridors, as a building's numbering does: on each level
//! the rooms are numbered in the order a walk along the corridors meets their doors
//! (depth first from the level's first junction), so the rooms down one corridor hold a
//! run of numbers and a board can sign them as one range ("Rooms 104 to 111").
//!
//! Why after the places are placed: where a place goes draws from the seeded random
//! source, and numbering draws nothing, so a building of a seed keeps its layout and
//! places whatever the numbering.

use super::Builder;

/// Renames every "Room ..." place of each level (`levels`: the level's junctions, the
/// first one the walk's start) to "Room {level}{nn}" in corridor-walk order.
pub(super) fn number_rooms_along_corridors(b: &mut Builder, levels: &[Vec<usize>]) {
    for (level, kept) in levels.iter().enumerate() {
        let Some(&start) = kept.first() else {
            continue;
        };
        let order = walk_order(b, start);
        let rooms: Vec<usize> = order
            .into_iter()
            .filter(|&n| {
                b.nodes[n].place.as_ref().is_some_and(|(name, category)| {
                    *category == Some("room") && name.starts_with("Room ")
                })
            })
            .collect();
        for &n in &rooms {
            if let Some((old, _)) = &b.nodes[n].place {
                b.names.remove(old);
            }
        }
        for (i, &n) in rooms.iter().enumerate() {
            let name = b.unique_name(&format!("Room {}{:02}", level, i + 1));
            b.nodes[n].place = Some((name, Some("room")));
        }
    }
}

/// Nodes of `start`'s level in depth-first order along the corridors (neighbours in
/// corridor order, so the walk is the same for the same building).
fn walk_order(b: &Builder, start: usize) -> Vec<usize> {
    let level = b.nodes[start].level;
    let mut seen = vec![false; b.nodes.len()];
    let mut order = Vec::new();
    let mut stack = vec![start];
    while let Some(n) = stack.pop() {
        if seen[n] || b.dropped.contains(&n) {
            continue;
        }
        seen[n] = true;
        order.push(n);
        // Pushed in reverse so that the first corridor is walked first.
        for &c in b.at[n].iter().rev() {
            let k = &b.corridors[c];
            let other = if k.a == n { k.b } else { k.a };
            if !seen[other] && b.nodes[other].level == level {
                stack.push(other);
            }
        }
    }
    order
}
