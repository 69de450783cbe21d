//! Consistency checks of a loaded floor plan: unreachable places and sign cues that
//! disagree with the graph (docs/FORMATS.md section 2), and the `map check` summary.

use super::*;
use crate::geometry::{bearing_difference_deg, wrap_deg};

/// How a cue relates to the graph.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum CueVerdict {
    Agrees,
    Disagrees {
        cue_bearing_deg: f64,
        path_bearing_deg: f64,
    },
    /// The cue names no place of the floor plan (common on real signs: shops, streets).
    UnknownPlace,
    /// The place is known but cannot be reached from the sign.
    Unreachable,
    /// Locational cues, and directions that give no bearing.
    NotChecked,
}

/// World bearing (degrees) a direction points to on a sign: `facing + 180 + offset`.
pub fn cue_world_bearing_deg(facing_deg: f64, direction: crate::cue::Direction) -> Option<f64> {
    direction
        .navigation_offset_deg()
        .map(|off| wrap_deg(facing_deg + 180.0 + off))
}

/// Checks every cue of a sign against the graph.
pub fn check_sign_cues(plan: &FloorPlan, sign: &SignFeature) -> Vec<(Cue, CueVerdict)> {
    check_cues(plan, std::slice::from_ref(sign))
        .pop()
        .unwrap_or_default()
}

/// Checks every cue of every sign, one sign's verdicts per entry. Names are resolved once
/// each and the walking distances to a place (and its namesakes; or to the rooms of a
/// range) are searched once however many cues name it, one target at a time and only as
/// far as the boards naming it ([`FloorPlan::distances_reaching`]): a 5,000-junction
/// building with 13,000 boards is checked in about a second, in memory for one field.
pub fn check_cues(plan: &FloorPlan, signs: &[SignFeature]) -> Vec<Vec<(Cue, CueVerdict)>> {
    // A cue's doors: those of the place it names and its namesakes, or of every room
    // of a range it names ("Rooms 101 to 108").
    let index = super::place_index::PlaceIndex::of(plan);
    let doors_of = |text: &str| match crate::room_range::RoomRange::parse(text) {
        Some(_) => index.cue_target_nodes(text),
        None => index
            .find_place(text)
            .map(|(p, _)| index.namesake_access_nodes(p)),
    };
    let mut resolved: std::collections::HashMap<&str, Option<Vec<usize>>> = Default::default();
    let mut verdicts: Vec<Vec<(Cue, CueVerdict)>> = Vec::with_capacity(signs.len());
    // (sign, cue, anchor) waiting for each target's distances.
    // Targets in first-seen order (a map keyed by door lists spent its time comparing them).
    let mut waiting_at: std::collections::HashMap<Vec<usize>, usize> = Default::default();
    // (doors, [(sign, cue, anchor)])
    type Waiting = (Vec<usize>, Vec<(usize, usize, usize)>);
    let mut waiting: Vec<Waiting> = Vec::new();
    for (s, sign) in signs.iter().enumerate() {
        let anchor = plan.sign_anchor_node(sign);
        let mut these = Vec::with_capacity(sign.cues.len());
        for (c, cue) in sign.cues.iter().enumerate() {
            let doors = resolved
                .entry(cue.place.as_str())
                .or_insert_with(|| doors_of(&cue.place));
            let verdict = match (doors.as_ref(), anchor) {
                (None, _) => CueVerdict::UnknownPlace,
                (Some(_), None) => CueVerdict::Unreachable,
                (Some(_), Some(_)) if cue.dir.is_locational() => CueVerdict::NotChecked,
                (Some(doors), Some(anchor)) => {
                    let at = *waiting_at.entry(doors.clone()).or_insert_with(|| {
                        waiting.push((doors.clone(), Vec::new()));
                        waiting.len() - 1
                    });
                    waiting[at].1.push((s, c, anchor));
                    CueVerdict::NotChecked
                }
            };
            these.push((cue.clone(), verdict));
        }
        verdicts.push(these);
    }
    // Each target's anchors, then each field searched as far as they need, one at a time.
    let anchors: Vec<Vec<usize>> = waiting
        .iter()
        .map(|(_, cues)| cues.iter().map(|&(_, _, anchor)| anchor).collect())
        .collect();
    let fields = plan.distances_reaching(
        waiting
            .iter()
            .zip(&anchors)
            .map(|((doors, _), anchors)| (doors.as_slice(), anchors.as_slice())),
    );
    for ((_, cues), dist) in waiting.iter().zip(fields) {
        for &(s, c, anchor) in cues {
            let (cue, verdict) = &mut verdicts[s][c];
            *verdict = verdict_on_path(plan, signs[s].facing_deg, cue, anchor, &dist);
        }
    }
    verdicts
}

/// How a cue at `anchor` relates to the shortest path down the distance field `dist`.
fn verdict_on_path(
    plan: &FloorPlan,
    facing_deg: f64,
    cue: &Cue,
    anchor: usize,
    dist: &impl DistanceField,
) -> CueVerdict {
    // An up or down arrow at a lift or stairs whose way to the place goes that way.
    let sense = cue.dir.vertical_sense();
    if sense != 0 && plan.first_level_change(anchor, dist).signum() == sense {
        return CueVerdict::Agrees;
    }
    let path_bearing_deg = match plan.path_bearing_deg(anchor, dist) {
        None if dist.at(anchor) == 0.0 => return CueVerdict::NotChecked,
        None => return CueVerdict::Unreachable,
        Some(b) => b,
    };
    let best = cue
        .dir
        .iter()
        .filter_map(|d| cue_world_bearing_deg(facing_deg, d))
        .min_by(|a, b| {
            bearing_difference_deg(*a, path_bearing_deg)
                .total_cmp(&bearing_difference_deg(*b, path_bearing_deg))
        });
    match best {
        None => CueVerdict::NotChecked,
        Some(b) if bearing_difference_deg(b, path_bearing_deg) <= 45.0 => CueVerdict::Agrees,
        Some(cue_bearing_deg) => CueVerdict::Disagrees {
            cue_bearing_deg,
            path_bearing_deg,
        },
    }
}

/// The warnings docs/FORMATS.md asks for, each naming the feature.
pub(crate) fn graph_warnings(plan: &FloorPlan) -> Vec<FloorPlanWarning> {
    let mut warnings = Vec::new();
    if plan.places.is_empty() {
        warnings.push(FloorPlanWarning {
            feature_id: None,
            message: "no named place (`metadata.name` on a node): no goal can be given on it"
                .into(),
        });
    }
    let main = plan.main_component();
    for p in &plan.places {
        let id = plan.nodes[p.node].id;
        if p.access_nodes.is_empty() {
            warnings.push(FloorPlanWarning {
                feature_id: Some(id),
                message: format!("place {:?} has no walkable route node", p.name),
            });
        } else if !p.access_nodes.iter().any(|&n| main[n]) {
            warnings.push(FloorPlanWarning {
                feature_id: Some(id),
                message: format!(
                    "place {:?} is unreachable from the rest of the graph",
                    p.name
                ),
            });
        }
    }
    warnings.extend(one_way_warnings(plan));
    warnings.extend(degree_warning(plan));
    // One name for several places: a goal or a cue naming it means the first of them.
    // Keyed as names compare, said as the first of them is written ("Lift Lobby", not
    // the key "LIFTLOBBY").
    let mut by_name: std::collections::BTreeMap<String, (String, Vec<i64>)> = Default::default();
    for p in &plan.places {
        by_name
            .entry(crate::cue::normalize_place_name(&p.name))
            .or_insert_with(|| (p.name.clone(), Vec::new()))
            .1
            .push(plan.nodes[p.node].id);
    }
    for (name, ids) in by_name.values().filter(|(_, ids)| ids.len() > 1) {
        warnings.push(FloorPlanWarning {
            feature_id: ids.first().copied(),
            message: format!(
                "place name {name:?} is used by {} places (ids {:?}): a goal or a cue naming it \
                 means the nearest of them",
                ids.len(),
                ids
            ),
        });
    }
    for e in plan.edges.iter().filter(|e| e.walkable) {
        if e.cost_m == 0.0 && e.start_id != e.end_id {
            warnings.push(FloorPlanWarning {
                feature_id: Some(e.id),
                message: "walkable edge with cost 0: a path through it costs nothing, so path \
                          lengths and SPL over it are wrong"
                    .to_string(),
            });
        } else if !e.cost_m.is_finite() {
            warnings.push(FloorPlanWarning {
                feature_id: Some(e.id),
                message: "walkable edge whose length is not finite (coordinates too large?): \
                          nothing beyond it is reachable"
                    .to_string(),
            });
        }
    }
    for (sign, checked) in plan.signs.iter().zip(check_cues(plan, &plan.signs)) {
        for (cue, verdict) in checked {
            if let CueVerdict::Disagrees {
                cue_bearing_deg,
                path_bearing_deg,
            } = verdict
            {
                warnings.push(FloorPlanWarning {
                    feature_id: Some(sign.id),
                    message: format!(
                        "cue {:?} {} points to {:.0} deg but the shortest path leaves at {:.0} deg",
                        cue.place,
                        serde_json::to_string(&cue.dir).unwrap_or_default(),
                        cue_bearing_deg,
                        path_bearing_deg
                    ),
                });
            }
        }
    }
    warnings
}

/// Places a robot can reach but not leave, or leave but not reach, because of one-way
/// edges; and how many walkable edges have no way back.
fn one_way_warnings(plan: &FloorPlan) -> Vec<FloorPlanWarning> {
    let mut warnings = Vec::new();
    let directed: std::collections::HashSet<(i64, i64)> = plan
        .edges
        .iter()
        .filter(|e| e.walkable)
        .map(|e| (e.start_id, e.end_id))
        .collect();
    let one_way: Vec<i64> = plan
        .edges
        .iter()
        .filter(|e| e.walkable && e.start_id != e.end_id)
        .filter(|e| !directed.contains(&(e.end_id, e.start_id)))
        .map(|e| e.id)
        .collect();
    if one_way.is_empty() {
        return warnings;
    }
    let (reach, back) = plan.main_way_both_directions();
    for p in &plan.places {
        if p.access_nodes.is_empty() {
            continue;
        }
        let id = plan.nodes[p.node].id;
        if !p.access_nodes.iter().any(|&n| reach[n]) {
            warnings.push(FloorPlanWarning {
                feature_id: Some(id),
                message: format!("place {:?} cannot be reached from the rest of the building: the one-way edges lead away from it", p.name),
            });
        } else if !p.access_nodes.iter().any(|&n| back[n]) {
            warnings.push(FloorPlanWarning {
                feature_id: Some(id),
                message: format!(
                    "place {:?} can be reached but not left: the one-way edges lead only into it",
                    p.name
                ),
            });
        }
    }
    // One-way corridors that leave every place reachable both ways are a design (a
    // loop walked one way); they are worth a word only where they cut a place off.
    if !warnings.is_empty() {
        warnings.insert(
            0,
            FloorPlanWarning {
                feature_id: one_way.first().copied(),
                message: format!(
                    "{} walkable edges go one way only (ids {:?}{}): a corridor walked both ways needs an edge each way",
                    one_way.len(),
                    &one_way[..one_way.len().min(8)],
                    if one_way.len() > 8 { ", ..." } else { "" }
                ),
            },
        );
    }
    warnings
}

/// Coordinates that are longitude and latitude, not metres: a whole building within a
/// degree, away from the origin.
fn degree_warning(plan: &FloorPlan) -> Option<FloorPlanWarning> {
    if plan.nodes.len() < 3 {
        return None;
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for n in &plan.nodes {
        x0 = x0.min(n.x_m);
        x1 = x1.max(n.x_m);
        y0 = y0.min(n.y_m);
        y1 = y1.max(n.y_m);
    }
    let in_degrees = x0 >= -180.0 && x1 <= 180.0 && y0 >= -90.0 && y1 <= 90.0;
    let tiny = (x1 - x0) < 0.5 && (y1 - y0) < 0.5;
    let away = x0.abs().max(y0.abs()) > 1.0;
    (in_degrees && tiny && away).then(|| FloorPlanWarning {
        feature_id: None,
        message: format!(
            "every node lies within {:.4} x {:.4} of ({x0:.4}, {y0:.4}): these look like longitude/latitude degrees, but floor plans are in metres (signnav map import turns OpenStreetMap into metres)",
            x1 - x0,
            y1 - y0
        ),
    })
}

/// What `signnav map check` prints.
#[derive(Clone, Debug, Serialize)]
pub struct MapSummary {
    pub name: String,
    pub nodes: usize,
    pub route_nodes: usize,
    pub walkable_edges: usize,
    pub non_walkable_edges: usize,
    pub places: usize,
    pub signs: usize,
    pub cues: usize,
    pub cues_agreeing: usize,
    pub cues_disagreeing: usize,
    pub cues_naming_unknown_places: usize,
    pub walls: usize,
    pub levels: Vec<i64>,
    pub unreachable_places: Vec<String>,
    pub warnings: Vec<FloorPlanWarning>,
}

/// One place of a plan as `map places` lists it: the goals a mission accepts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaceListing {
    pub name: String,
    pub id: i64,
    pub level: i64,
    pub category: Option<String>,
    pub aliases: Vec<String>,
    /// Whether any route node stands for it (a mission can get there).
    pub reachable: bool,
}

impl std::fmt::Display for PlaceListing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:<32} level {}", self.name, self.level)?;
        if let Some(c) = &self.category {
            write!(f, "  {c}")?;
        }
        if !self.aliases.is_empty() {
            write!(f, "  (also {})", self.aliases.join(", "))?;
        }
        Ok(())
    }
}

/// The places of `plan`, in the plan's order.
pub fn place_listing(plan: &FloorPlan) -> Vec<PlaceListing> {
    plan.places
        .iter()
        .map(|p| PlaceListing {
            name: p.name.clone(),
            id: plan.nodes[p.node].id,
            level: plan.nodes[p.node].level,
            category: p.category.clone(),
            aliases: p.aliases.clone(),
            reachable: !p.access_nodes.is_empty(),
        })
        .collect()
}

pub fn summarize(plan: &FloorPlan) -> MapSummary {
    let mut agree = 0;
    let mut disagree = 0;
    let mut unknown = 0;
    let mut cues = 0;
    for checked in check_cues(plan, &plan.signs) {
        for (_, verdict) in checked {
            cues += 1;
            match verdict {
                CueVerdict::Agrees => agree += 1,
                CueVerdict::Disagrees { .. } => disagree += 1,
                CueVerdict::UnknownPlace => unknown += 1,
                _ => {}
            }
        }
    }
    let main = plan.main_component();
    let (reach, back) = plan.main_way_both_directions();
    let unreachable_places = plan
        .places
        .iter()
        .filter(|p| {
            !p.access_nodes.iter().any(|&n| main[n])
                || !p.access_nodes.iter().any(|&n| reach[n])
                || !p.access_nodes.iter().any(|&n| back[n])
        })
        .map(|p| p.name.clone())
        .collect();
    let mut levels: Vec<i64> = plan.nodes.iter().map(|n| n.level).collect();
    levels.sort_unstable();
    levels.dedup();
    MapSummary {
        name: plan.name.clone(),
        nodes: plan.nodes.len(),
        route_nodes: plan.route_nodes().count(),
        walkable_edges: plan.walkable_edge_count(),
        non_walkable_edges: plan.edges.len() - plan.walkable_edge_count(),
        places: plan.places.len(),
        signs: plan.signs.len(),
        cues,
        cues_agreeing: agree,
        cues_disagreeing: disagree,
        cues_naming_unknown_places: unknown,
        walls: plan.walls.len(),
        levels,
        unreachable_places,
        warnings: plan.warnings.clone(),
    }
}

/// Unreachable places the summary names on its line (a plan whose doors are not joined
/// to its corridors printed thousands of names on one line).
const UNREACHABLE_NAMED: usize = 12;

impl std::fmt::Display for MapSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "floor plan {:?}", self.name)?;
        writeln!(
            f,
            "  nodes            {} ({} route nodes)",
            self.nodes, self.route_nodes
        )?;
        writeln!(
            f,
            "  walkable edges   {} (+{} not walkable)",
            self.walkable_edges, self.non_walkable_edges
        )?;
        writeln!(f, "  levels           {:?}", self.levels)?;
        writeln!(f, "  places           {}", self.places)?;
        writeln!(f, "  signs            {} with {} cues: {} agree with the graph, {} disagree, {} name places not in the plan",
            self.signs, self.cues, self.cues_agreeing, self.cues_disagreeing, self.cues_naming_unknown_places)?;
        writeln!(f, "  walls            {}", self.walls)?;
        writeln!(
            f,
            "  unreachable      {} places{}",
            self.unreachable_places.len(),
            match self.unreachable_places.len() {
                0 => String::new(),
                n if n <= UNREACHABLE_NAMED => format!(": {}", self.unreachable_places.join(", ")),
                n => format!(
                    ": {}, and {} more (`--json` lists them all)",
                    self.unreachable_places[..UNREACHABLE_NAMED].join(", "),
                    n - UNREACHABLE_NAMED
                ),
            }
        )?;
        for w in &self.warnings {
            match w.feature_id {
                Some(id) => writeln!(f, "  warning: feature id {id}: {}", w.message)?,
                None => writeln!(f, "  warning: {}", w.message)?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan whose rooms are not joined to its corridor: the summary names a dozen of
    /// them and counts the rest, on one short line, and the JSON keeps every name.
    #[test]
    fn the_summary_names_a_dozen_unreachable_places_and_counts_the_rest() {
        let mut features = vec![
            serde_json::json!({"type": "Feature", "properties": {"id": 1, "frame": "map", "metadata": {"level": 0}}, "geometry": {"type": "Point", "coordinates": [0.0, 0.0]}}),
            serde_json::json!({"type": "Feature", "properties": {"id": 2, "frame": "map", "metadata": {"level": 0}}, "geometry": {"type": "Point", "coordinates": [10.0, 0.0]}}),
            serde_json::json!({"type": "Feature", "properties": {"id": 3, "startid": 1, "endid": 2, "metadata": {}}, "geometry": {"type": "MultiLineString", "coordinates": [[[0.0, 0.0], [10.0, 0.0]]]}}),
        ];
        for i in 0..300 {
            features.push(serde_json::json!({"type": "Feature", "properties": {"id": 100 + i, "frame": "map", "metadata": {"level": 0, "kind": "place", "name": format!("Room {i}")}}, "geometry": {"type": "Point", "coordinates": [i as f64, 50.0]}}));
        }
        let text = serde_json::json!({"type": "FeatureCollection", "features": features});
        let plan = parse_floor_plan(&text.to_string(), "rooms").unwrap();
        let summary = summarize(&plan);
        assert_eq!(summary.unreachable_places.len(), 300);
        let shown = summary.to_string();
        let line = shown
            .lines()
            .find(|l| l.trim_start().starts_with("unreachable"))
            .unwrap();
        assert!(line.contains("300 places: Room 0, "), "{line}");
        assert!(
            line.ends_with("and 288 more (`--json` lists them all)"),
            "{line}"
        );
        assert!(line.len() < 200, "{} characters", line.len());
    }
}
