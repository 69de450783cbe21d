//! Between floors: flights of steps and escalators mapped as ways over two floors, and
//! lifts and staircases mapped as nodes, rooms or areas over several: a node on each floor
//! joined to it, rides between consecutive floors with their travel costs.

use super::*;

/// A lift or staircase as found: label, tags, kind, position, its OSM node (a lift node on
/// the paths of each floor), its outline (for its doors), its floors.
type Shaft = (
    String,
    Tags,
    Role,
    [f64; 2],
    Option<i64>,
    Vec<i64>,
    BTreeSet<i64>,
);

impl Builder<'_> {
    /// A path whose `level` spans floors (steps "0;1", a ramp "0-1"): one link from its
    /// lower end to its upper, priced as stairs or an escalator.
    pub(super) fn floor_changing_path(&mut self, f: &Feature, refs: &[i64]) {
        let (Some(&low), Some(&high)) = (f.floors.first(), f.floors.last()) else {
            return;
        };
        let (Some(&first), Some(&last)) = (refs.first(), refs.last()) else {
            return;
        };
        let tag_of = |n: i64, k: &str| self.data.nodes.get(&n).is_some_and(|node| node.tags.has(k));
        let first_is_low = if tag_of(first, "point:lowest") || tag_of(last, "point:highest") {
            true
        } else if tag_of(first, "point:highest") || tag_of(last, "point:lowest") {
            false
        } else {
            f.tags.get("incline") != Some("down")
        };
        let (low_node, high_node) = if first_is_low {
            (first, last)
        } else {
            (last, first)
        };
        let floors = high - low;
        let (Some(a), Some(b)) = (
            self.way_vertex(low_node, low),
            self.way_vertex(high_node, high),
        ) else {
            return;
        };
        let points: Vec<[f64; 2]> = refs.iter().filter_map(|&n| self.xy(n)).collect();
        let length: f64 = points
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let per_floor = if f.tags.has("conveying") {
            ESCALATOR_COST_PER_FLOOR_M
        } else {
            STAIRS_COST_PER_FLOOR_M
        };
        let link = self.net.add_link(
            a,
            b,
            LinkKind::Vertical,
            Some(length + per_floor * floors as f64),
        );
        let mut via: Vec<[f64; 2]> = points
            .get(1..points.len().saturating_sub(1))
            .unwrap_or_default()
            .to_vec();
        if !first_is_low {
            via.reverse();
        }
        self.net.links[link].via = via;
        for v in [a, b] {
            self.net.vertices[v].keep = true;
            if self.net.walk_degree()[v] == 0 {
                self.net.join(v, PATH_END_TO_AREA_M, false);
            }
        }
        self.report.floor_links += 1;
    }

    /// Lifts and staircases (nodes, rooms or areas over several floors): a node on each
    /// floor joined to it, rides between consecutive floors.
    pub(super) fn shafts(&mut self, features: &[Feature]) {
        let mut shafts: Vec<Shaft> = Vec::new();
        for f in features
            .iter()
            .filter(|f| matches!(f.role, Role::Lift | Role::Stairs))
        {
            match &f.shape {
                Shape::Area { outline, polygon } => {
                    if let Some(c) = polygon.interior_point() {
                        shafts.push((
                            f.label.clone(),
                            f.tags.clone(),
                            f.role,
                            [c.x(), c.y()],
                            None,
                            outline.clone(),
                            f.floors.clone(),
                        ));
                    }
                }
                Shape::Line(_) => {} // an elevator drawn as a line: its ends are its nodes
            }
        }
        let on_ways = outline_floors(features);
        let mut lift_nodes: Vec<(i64, Tags)> = self
            .data
            .nodes
            .iter()
            .filter(|(_, n)| n.tags.is("highway", "elevator"))
            .map(|(&id, n)| (id, n.tags.clone()))
            .collect();
        lift_nodes.sort_unstable_by_key(|(id, _)| *id);
        for (id, tags) in lift_nodes {
            if let Some(xy) = self.xy(id) {
                let floors = self.node_floors(id, &tags, &on_ways);
                shafts.push((
                    format!("node {id}"),
                    tags,
                    Role::Lift,
                    xy,
                    Some(id),
                    Vec::new(),
                    floors,
                ));
            }
        }
        for (label, tags, role, xy, node, outline, floors) in shafts {
            let Some((name, aliases, category)) = place_of(&tags, role) else {
                continue;
            };
            let mut at_floor: Vec<(i64, usize)> = Vec::new();
            for &floor in &floors {
                let v = match node.and_then(|n| self.way_vertex.get(&(n, floor)).copied()) {
                    Some(v) => v,
                    None => {
                        let v = self.net.add_vertex(xy, floor);
                        let doors: Vec<usize> = outline
                            .iter()
                            .filter_map(|&n| self.door_vertex.get(&(n, floor)).copied())
                            .collect();
                        if !doors.is_empty() {
                            for d in doors.into_iter().take(8) {
                                self.net
                                    .add_link(v, d, LinkKind::Walk { skeleton: false }, None);
                            }
                        } else if !self.net.join(v, POINT_JOIN_M, false) {
                            continue;
                        }
                        v
                    }
                };
                self.net.vertices[v].keep = true;
                at_floor.push((floor, v));
                self.mark_place(v, &name, &aliases, &category);
            }
            if at_floor.len() < floors.len().min(2) || at_floor.len() < 2 {
                if floors.len() >= 2 && self.report.warnings.len() < 200 {
                    self.report.warnings.push(format!(
                        "{label} ({name}): reached on {} of its {} floors",
                        at_floor.len(),
                        floors.len()
                    ));
                }
                continue;
            }
            for pair in at_floor.windows(2) {
                let ((fa, a), (fb, b)) = (pair[0], pair[1]);
                let floors = (fb - fa) as f64;
                let cost = match role {
                    Role::Lift => LIFT_COST_BASE_M + LIFT_COST_PER_FLOOR_M * floors,
                    _ => STAIRS_COST_PER_FLOOR_M * floors,
                };
                self.net.add_link(a, b, LinkKind::Vertical, Some(cost));
            }
            self.report.floor_links += at_floor.len() - 1;
            if role == Role::Lift {
                self.report.lifts += 1;
            } else {
                self.report.staircases += 1;
            }
        }
    }
}
