//! Where a mission goes and, in the simulator, where it starts: the goal name resolved
//! against the plan's places (suggestions for a misspelling, a refusal for a tie), the
//! default start (the route node farthest from the goal) and heading.

use super::MissionError;
use crate::cue::{place_name_similarity, PLACE_MATCH_THRESHOLD};
use crate::floorplan::cue_targets::noun_fits;
use crate::floorplan::FloorPlan;
use crate::room_range::RoomNumber;

/// A goal that is a room number ("2-241", "room 2-241", "Room 2086") is the one place
/// with exactly that number (of the goal's noun, where it has one); `None` when no place
/// has it, so that the name is matched as any other.
fn room_of_number(plan: &FloorPlan, goal: &str) -> Result<Option<usize>, MissionError> {
    let Some(number) = RoomNumber::in_name(goal) else {
        return Ok(None);
    };
    // A goal spelt as a place is named is that place ("Makers@SoC 01-19" beside a bare
    // "01-19"): the name lookup below has it.
    if plan
        .find_place(goal)
        .is_some_and(|(_, score)| score >= 0.999)
    {
        return Ok(None);
    }
    let words: Vec<&str> = goal.split_whitespace().collect();
    let noun = (words.len() == 2).then(|| words[0]);
    if words.len() > 2 {
        return Ok(None);
    }
    let mut found: Vec<usize> = (0..plan.places.len())
        .filter(|&p| plan.room_number(p).as_ref() == Some(&number))
        .filter(|&p| noun.is_none_or(|n| noun_fits(n, &plan.places[p].name)))
        .collect();
    // Namesakes ("Room 101" on two wings) are one goal: the nearest of them is meant.
    found.sort_by_key(|&p| crate::cue::normalize_place_name(&plan.places[p].name));
    found.dedup_by(|a, b| {
        crate::cue::normalize_place_name(&plan.places[*a].name)
            == crate::cue::normalize_place_name(&plan.places[*b].name)
    });
    match found.as_slice() {
        [] => Ok(None),
        [one] => Ok(Some(*one)),
        _ => Err(MissionError::AmbiguousGoal {
            goal: goal.to_string(),
            candidates: found.iter().map(|&p| plan.places[p].name.clone()).collect(),
        }),
    }
}

/// Resolves a goal name against the floor plan's places.
pub fn resolve_goal(plan: &FloorPlan, goal: &str) -> Result<usize, MissionError> {
    if let Some(p) = room_of_number(plan, goal)? {
        return Ok(p);
    }
    match plan.find_place(goal) {
        Some((p, score)) => {
            // "Tower" matches "Tower A" and "Tower B" alike: refuse rather than pick one.
            let mut rivals: Vec<String> = plan
                .places
                .iter()
                .filter(|q| {
                    crate::cue::normalize_place_name(&q.name)
                        != crate::cue::normalize_place_name(&plan.places[p].name)
                })
                .filter(|q| {
                    let s = std::iter::once(&q.name)
                        .chain(&q.aliases)
                        .map(|n| place_name_similarity(goal, n))
                        .fold(0.0, f64::max);
                    s >= PLACE_MATCH_THRESHOLD && s >= score - 0.02
                })
                .map(|q| q.name.clone())
                .collect();
            if score < 0.999 && !rivals.is_empty() {
                rivals.insert(0, plan.places[p].name.clone());
                rivals.sort();
                rivals.dedup();
                return Err(MissionError::AmbiguousGoal {
                    goal: goal.to_string(),
                    candidates: rivals,
                });
            }
            Ok(p)
        }
        None => {
            // A goal that starts the name of exactly one place is that place ("Visitor"
            // for "Visitor Lift Lobby A"); of several, it is ambiguous ("Tower").
            let key = crate::cue::normalize_place_name(goal);
            if key.chars().count() >= 4 {
                let starting = one_name_of(plan, goal, |q| {
                    std::iter::once(&q.name)
                        .chain(&q.aliases)
                        .any(|n| crate::cue::normalize_place_name(n).starts_with(&key))
                });
                if let Some(found) = starting {
                    return found;
                }
            }
            // A kind of place by a common word ("lift", "WC"): the one place of that
            // category, or the names to choose from.
            if let Some(category) = category_of_word(goal) {
                let of_kind = one_name_of(plan, goal, |q| {
                    q.category
                        .as_deref()
                        .is_some_and(|c| c.eq_ignore_ascii_case(category))
                });
                if let Some(found) = of_kind {
                    return found;
                }
            }
            // Suggestions by plain spelling ("Tower D" -> Tower A, B, C): the place-name
            // match refuses names that differ in an identifier on purpose, which is what
            // someone who mistyped one wants to see.
            let mut scored: Vec<(f64, &str)> = plan
                .places
                .iter()
                .map(|p| {
                    let spelling = strsim::normalized_levenshtein(
                        &key,
                        &crate::cue::normalize_place_name(&p.name),
                    );
                    (
                        spelling.max(place_name_similarity(goal, &p.name)),
                        p.name.as_str(),
                    )
                })
                .collect();
            scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
            scored.dedup_by(|a, b| a.1 == b.1);
            Err(MissionError::UnknownGoal {
                goal: goal.to_string(),
                map: plan.name.clone(),
                suggestions: scored.iter().take(3).map(|(_, n)| n.to_string()).collect(),
            })
        }
    }
}

/// The places that `fits`, by name (namesakes once): `None` for none, the place for one
/// name, and an ambiguous goal naming them for several.
fn one_name_of(
    plan: &FloorPlan,
    goal: &str,
    fits: impl Fn(&crate::floorplan::Place) -> bool,
) -> Option<Result<usize, MissionError>> {
    let mut names: Vec<(usize, String)> = plan
        .places
        .iter()
        .enumerate()
        .filter(|(_, q)| fits(q))
        .map(|(i, q)| (i, q.name.clone()))
        .collect();
    names.sort_by(|a, b| a.1.cmp(&b.1));
    names.dedup_by(|a, b| {
        crate::cue::normalize_place_name(&a.1) == crate::cue::normalize_place_name(&b.1)
    });
    match names.len() {
        0 => None,
        1 => Some(Ok(names[0].0)),
        _ => Some(Err(MissionError::AmbiguousGoal {
            goal: goal.to_string(),
            candidates: names.into_iter().map(|(_, n)| n).collect(),
        })),
    }
}

/// The place category a common word asks for: "lift", "elevator" -> `lift`; "toilet",
/// "WC", "restroom", "bathroom", "washroom" -> `toilet`; "exit", "way out" -> `exit`;
/// "stairs", "staircase", "stairway" -> `stairs` (case and a plural `s` ignored).
fn category_of_word(goal: &str) -> Option<&'static str> {
    let word = goal.trim().to_lowercase();
    let word = word.strip_suffix('s').unwrap_or(&word);
    Some(match word {
        "lift" | "elevator" => "lift",
        "toilet" | "wc" | "restroom" | "bathroom" | "washroom" | "lavatory" => "toilet",
        "exit" | "way out" => "exit",
        "stair" | "staircase" | "stairway" => "stairs",
        _ => return None,
    })
}

/// The route node farthest (walking) from the goal, ties by id: a fixed, far start.
pub fn default_start(plan: &FloorPlan, goal_place: usize) -> Option<usize> {
    let d = plan.distances_to(&plan.namesake_access_nodes(goal_place));
    plan.route_nodes()
        .filter(|&n| d[n].is_finite())
        .max_by(|&a, &b| {
            d[a].total_cmp(&d[b])
                .then(plan.nodes[b].id.cmp(&plan.nodes[a].id))
        })
}

/// Along the start node's first walkable edge (by id).
pub fn default_heading_rad(plan: &FloorPlan, node: usize) -> f64 {
    plan.outgoing_walkable(node)
        .first()
        .and_then(|&e| plan.edge_bearing_deg(e))
        .unwrap_or(0.0)
        .to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::{parse_floor_plan, DEFAULT_MAP_GEOJSON};

    /// Common words for a kind of place find it: the one place of its category, or the
    /// names to choose from; a word for a kind the plan lacks points to `map places`.
    #[test]
    fn goals_by_common_words_find_the_kind_of_place() {
        let hospital = parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").unwrap();
        for word in ["WC", "restroom", "Bathrooms", "toilet"] {
            let p = resolve_goal(&hospital, word).unwrap();
            assert_eq!(
                hospital.places[p].category.as_deref(),
                Some("toilet"),
                "{word}"
            );
        }
        let lift = resolve_goal(&hospital, "elevator").unwrap();
        assert_eq!(hospital.places[lift].category.as_deref(), Some("lift"));
        let e = resolve_goal(&hospital, "stairs").unwrap_err().to_string();
        assert!(e.contains("map places"), "{e}");
        let node = |id: i64, name: &str| {
            serde_json::json!({"type": "Feature", "properties": {"id": id, "metadata":
                {"name": name, "category": "lift"}},
                "geometry": {"type": "Point", "coordinates": [id as f64 * 10.0, 0.0]}})
        };
        let edge = |id: i64, a: i64, b: i64| {
            serde_json::json!({"type": "Feature", "properties": {"id": id, "startid": a, "endid": b},
                "geometry": {"type": "LineString", "coordinates": []}})
        };
        let two_lifts = serde_json::json!({"type": "FeatureCollection", "features": [
            node(1, "North Core"), node(2, "South Core"), edge(3, 1, 2), edge(4, 2, 1)
        ]});
        let plan = parse_floor_plan(&two_lifts.to_string(), "t").unwrap();
        match resolve_goal(&plan, "lifts") {
            Err(MissionError::AmbiguousGoal { candidates, .. }) => {
                assert_eq!(candidates, vec!["North Core", "South Core"])
            }
            other => panic!("{other:?}"),
        }
    }
}
