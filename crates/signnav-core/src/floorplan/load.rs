//! Parsing GeoJSON into a [`FloorPlan`], collecting every problem with its feature id
//! instead of stopping at the first, so a user fixes a file in one pass.

use super::fields::{metadata_problems, shown, MAX_EDGE_COST_M};
use super::*;
use crate::cue::Cue;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

pub fn load_floor_plan_file(path: &Path) -> Result<FloorPlan, FloorPlanError> {
    if !path.exists() {
        return Err(FloorPlanError::NotFound {
            path: path.display().to_string(),
            nearest: nearest_named_geojson(path).map(|p| p.display().to_string()),
        });
    }
    let text = crate::input_file::read_to_string(path, crate::input_file::MAX_TEXT_FILE_BYTES)
        .map_err(|source| FloorPlanError::Io {
            path: path.display().to_string(),
            source,
        })?;
    let fallback_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "floor plan".to_string());
    parse_floor_plan(&text, &fallback_name)
}

/// The `*.geojson` beside `path` whose name is nearest its name (a typo's likely meaning),
/// if one is near enough; at most 10,000 directory entries are looked at.
fn nearest_named_geojson(path: &Path) -> Option<std::path::PathBuf> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let wanted = path
        .file_name()
        .map(|n| n.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .take(10_000)
        .filter(|p| p.extension().is_some_and(|x| x == "geojson"))
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().to_lowercase();
            Some((strsim::normalized_levenshtein(&wanted, &name), p))
        })
        .filter(|(score, _)| *score >= 0.5)
        .max_by(|a, b| a.0.total_cmp(&b.0).then_with(|| b.1.cmp(&a.1)))
        .map(|(_, p)| p)
}

/// Parses and validates GeoJSON text. `fallback_name` names the plan when the file has
/// no top-level `name`.
pub fn parse_floor_plan(text: &str, fallback_name: &str) -> Result<FloorPlan, FloorPlanError> {
    let root: Value = serde_json::from_str(text)?;
    let mut problems = Vec::new();
    let problem =
        |problems: &mut Vec<FeatureProblem>, id: Option<i64>, index: usize, reason: String| {
            problems.push(FeatureProblem {
                feature_id: id,
                feature_index: index,
                reason,
            })
        };
    if root.get("type").and_then(Value::as_str) != Some("FeatureCollection") {
        problem(
            &mut problems,
            None,
            0,
            "top level must be a GeoJSON FeatureCollection".into(),
        );
        return Err(FloorPlanError::Invalid { problems });
    }
    let name = root
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or(fallback_name)
        .to_string();
    let Some(features) = root.get("features").and_then(Value::as_array) else {
        problem(&mut problems, None, 0, "`features` must be an array".into());
        return Err(FloorPlanError::Invalid { problems });
    };

    let mut nodes = Vec::new();
    let mut misplaced: Vec<FloorPlanWarning> = Vec::new();
    let mut raw_edges: Vec<(usize, FloorEdge)> = Vec::new();
    let mut signs = Vec::new();
    let mut walls = Vec::new();
    let mut seen_ids: BTreeSet<i64> = BTreeSet::new();

    for (index, feature) in features.iter().enumerate() {
        let props = feature.get("properties").cloned().unwrap_or(Value::Null);
        let meta = props.get("metadata").cloned().unwrap_or(Value::Null);
        let kind = meta.get("kind").and_then(Value::as_str).unwrap_or("");
        let id = match props.get("id") {
            Some(v) => match v.as_i64() {
                Some(id) => Some(id),
                None => {
                    problem(
                        &mut problems,
                        None,
                        index,
                        format!("`id` must be an integer, found {}", shown(v)),
                    );
                    continue;
                }
            },
            None => None,
        };
        if let Some(id) = id {
            if !seen_ids.insert(id) {
                problem(&mut problems, Some(id), index, "duplicate id".into());
                continue;
            }
        }
        let geometry = feature.get("geometry").cloned().unwrap_or(Value::Null);
        let geometry_type = geometry.get("type").and_then(Value::as_str).unwrap_or("");
        let coordinates = geometry.get("coordinates").cloned().unwrap_or(Value::Null);
        let wrong_types = metadata_problems(&meta);
        if !wrong_types.is_empty() {
            for reason in wrong_types {
                problem(&mut problems, id, index, reason);
            }
            continue;
        }
        let level = meta.get("level").and_then(Value::as_i64).unwrap_or(0);

        if kind == "wall" {
            let polylines = match geometry_type {
                "LineString" => read_line(&coordinates).map(|l| vec![l]),
                "MultiLineString" | "Polygon" => read_lines(&coordinates),
                other => Err(format!(
                    "a wall needs LineString or Polygon geometry, found {other:?}"
                )),
            };
            match polylines {
                Ok(lines) => {
                    walls.extend(lines.into_iter().map(|points| Wall { id, level, points }))
                }
                Err(reason) => problem(&mut problems, id, index, reason),
            }
            continue;
        }

        let Some(id) = id else {
            problem(
                &mut problems,
                None,
                index,
                "missing integer `properties.id`".into(),
            );
            continue;
        };

        match geometry_type {
            "Point" => {
                let point = match read_point(&coordinates) {
                    Ok(p) => p,
                    Err(reason) => {
                        problem(&mut problems, Some(id), index, reason);
                        continue;
                    }
                };
                if kind == "sign" {
                    match read_sign(id, point, level, &meta) {
                        Ok(sign) => signs.push(sign),
                        Err(reason) => problem(&mut problems, Some(id), index, reason),
                    }
                    continue;
                }
                let str_field = |k: &str| meta.get(k).and_then(Value::as_str).map(str::to_string);
                // A name where GeoJSON habit puts it (`properties.name`) and not where this
                // format reads it would make the place vanish without a word.
                for key in ["name", "aliases", "category", "level", "kind"] {
                    if props.get(key).is_some() && meta.get(key).is_none() {
                        misplaced.push(FloorPlanWarning {
                            feature_id: Some(id),
                            message: format!(
                                "`properties.{key}` is not read: write it as `properties.metadata.{key}`"
                            ),
                        });
                    }
                }
                if str_field("name").is_some_and(|n| n.trim().is_empty()) {
                    misplaced.push(FloorPlanWarning {
                        feature_id: Some(id),
                        message: "`metadata.name` is empty: this node is no place".into(),
                    });
                }
                let aliases = meta
                    .get("aliases")
                    .and_then(Value::as_array)
                    .map(|a| a.iter().filter_map(Value::as_str).map(str::to_string).collect())
                    .unwrap_or_default();
                nodes.push(FloorNode {
                    id,
                    x_m: point[0],
                    y_m: point[1],
                    level,
                    kind: if kind.is_empty() { "junction".into() } else { kind.to_string() },
                    node_type: str_field("type"),
                    name: str_field("name").filter(|n| !n.trim().is_empty()),
                    aliases,
                    category: str_field("category"),
                });
            }
            "LineString" | "MultiLineString" => {
                let points = match geometry_type {
                    "LineString" => read_line(&coordinates),
                    _ => read_lines(&coordinates).map(|ls| ls.concat()),
                };
                let points = match points {
                    Ok(p) => p,
                    Err(reason) => {
                        problem(&mut problems, Some(id), index, reason);
                        continue;
                    }
                };
                let (Some(start_id), Some(end_id)) = (
                    props.get("startid").and_then(Value::as_i64),
                    props.get("endid").and_then(Value::as_i64),
                ) else {
                    problem(&mut problems, Some(id), index, "an edge needs integer `startid` and `endid`".into());
                    continue;
                };
                let edge_type = meta.get("type").and_then(Value::as_str).map(str::to_string);
                let walkable = !matches!(edge_type.as_deref(), Some("virtual") | Some("hierarchical"));
                let cost = match props.get("cost") {
                    None | Some(Value::Null) => None,
                    Some(v) => match v.as_f64() {
                        Some(c) if (0.0..=MAX_EDGE_COST_M).contains(&c) => Some(c),
                        _ => {
                            problem(&mut problems, Some(id), index, format!("`cost` must be a number of metres from 0 to {MAX_EDGE_COST_M}, found {}", shown(v)));
                            continue;
                        }
                    },
                };
                if start_id == end_id {
                    // Real converted graphs have them (the NUS campus has one): said, and
                    // left out rather than refusing the building.
                    misplaced.push(FloorPlanWarning {
                        feature_id: Some(id),
                        message: format!("an edge from node {start_id} to itself goes nowhere: left out"),
                    });
                    continue;
                }
                raw_edges.push((
                    index,
                    FloorEdge {
                        id,
                        start_id,
                        end_id,
                        cost_m: cost.unwrap_or(f64::NAN),
                        length_m: 0.0,
                        walkable,
                        edge_type,
                        points,
                    },
                ));
            }
            other => problem(
                &mut problems,
                Some(id),
                index,
                format!("unsupported geometry type {other:?} (nodes are Point, edges LineString or MultiLineString)"),
            ),
        }
    }

    let node_index_by_id: BTreeMap<i64, usize> =
        nodes.iter().enumerate().map(|(i, n)| (n.id, i)).collect();
    let mut edges = Vec::new();
    for (index, mut edge) in raw_edges {
        let mut missing = Vec::new();
        for end in [edge.start_id, edge.end_id] {
            if !node_index_by_id.contains_key(&end) {
                missing.push(end);
            }
        }
        if !missing.is_empty() {
            problem(
                &mut problems,
                Some(edge.id),
                index,
                format!("edge names missing node(s) {missing:?}"),
            );
            continue;
        }
        let start = &nodes[node_index_by_id[&edge.start_id]];
        let end = &nodes[node_index_by_id[&edge.end_id]];
        // Geometry may be absent, degenerate or stop short of the nodes (converted graphs):
        // the route always runs from the start node's point to the end node's.
        let (a, b) = ([start.x_m, start.y_m], [end.x_m, end.y_m]);
        let near = |p: &[f64; 2], q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) <= 0.01;
        if edge.points.first().is_none_or(|p| !near(p, &a)) {
            edge.points.insert(0, a);
        }
        if edge.points.last().is_none_or(|p| !near(p, &b)) {
            edge.points.push(b);
        }
        edge.length_m = crate::geometry::polyline_length(&edge.points);
        if edge.cost_m.is_nan() {
            edge.cost_m = edge.length_m;
        }
        edges.push(edge);
    }

    if !problems.is_empty() {
        return Err(FloorPlanError::Invalid { problems });
    }

    let mut graph = DiGraph::new();
    for i in 0..nodes.len() {
        graph.add_node(i);
    }
    for (i, e) in edges.iter().enumerate() {
        if e.walkable {
            graph.add_edge(
                NodeIndex::new(node_index_by_id[&e.start_id]),
                NodeIndex::new(node_index_by_id[&e.end_id]),
                i,
            );
        }
    }

    let mut plan = FloorPlan {
        name,
        nodes,
        edges,
        signs,
        walls,
        places: Vec::new(),
        warnings: Vec::new(),
        graph,
        node_index_by_id,
        route_grid: Default::default(),
    };
    plan.route_grid = super::route_grid::RouteGrid::new(
        plan.route_nodes()
            .map(|n| (n, plan.nodes[n].x_m, plan.nodes[n].y_m, plan.nodes[n].level)),
    );
    plan.places = collect_places(&plan);
    plan.warnings = misplaced;
    plan.warnings.extend(super::check::graph_warnings(&plan));
    Ok(plan)
}

fn collect_places(plan: &FloorPlan) -> Vec<Place> {
    // Portals: for SignLoc graphs, a room is joined to its doors by non-walkable edges.
    let mut linked: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
    for e in plan.edges.iter().filter(|e| !e.walkable) {
        if e.edge_type.as_deref() == Some("hierarchical") {
            continue;
        }
        if let (Some(a), Some(b)) = (plan.node_index(e.start_id), plan.node_index(e.end_id)) {
            linked.entry(a).or_default().insert(b);
            linked.entry(b).or_default().insert(a);
        }
    }
    plan.nodes
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            let name = n.name.clone()?;
            let access_nodes = if plan.is_route_node(i) {
                vec![i]
            } else {
                linked
                    .get(&i)
                    .map(|s| {
                        s.iter()
                            .copied()
                            .filter(|&m| plan.is_route_node(m))
                            .collect()
                    })
                    .unwrap_or_default()
            };
            Some(Place {
                node: i,
                name,
                aliases: n.aliases.clone(),
                category: n.category.clone(),
                access_nodes,
            })
        })
        .collect()
}

fn read_point(v: &Value) -> Result<[f64; 2], String> {
    let arr = v
        .as_array()
        .ok_or("Point coordinates must be an array [x, y]")?;
    if arr.len() < 2 {
        return Err("Point coordinates need at least [x, y]".into());
    }
    let x = arr[0].as_f64().ok_or("coordinates must be numbers")?;
    let y = arr[1].as_f64().ok_or("coordinates must be numbers")?;
    if !x.is_finite() || !y.is_finite() {
        return Err("non-finite coordinates".into());
    }
    Ok([x, y])
}

fn read_line(v: &Value) -> Result<Vec<[f64; 2]>, String> {
    v.as_array()
        .ok_or_else(|| "line coordinates must be an array of points".to_string())?
        .iter()
        .map(read_point)
        .collect()
}

fn read_lines(v: &Value) -> Result<Vec<Vec<[f64; 2]>>, String> {
    v.as_array()
        .ok_or_else(|| "coordinates must be an array of lines".to_string())?
        .iter()
        .map(read_line)
        .collect()
}

fn read_sign(id: i64, point: [f64; 2], level: i64, meta: &Value) -> Result<SignFeature, String> {
    let facing_deg = match meta.get("facing_deg") {
        None | Some(Value::Null) => return Err("a sign needs `metadata.facing_deg`".into()),
        Some(v) => v
            .as_f64()
            .filter(|f| f.is_finite())
            .ok_or_else(|| format!("`facing_deg` must be a finite number, found {}", shown(v)))?,
    };
    let cues_value = meta.get("cues").ok_or("a sign needs `metadata.cues`")?;
    let cues = read_cues(cues_value).map_err(|e| format!("in `cues`: {e}"))?;
    let reading = match meta.get("reading") {
        None | Some(Value::Null) => None,
        Some(v) => Some(read_cues(v).map_err(|e| format!("in `reading`: {e}"))?),
    };
    let size_m = match meta.get("size_m") {
        None | Some(Value::Null) => [1.2, 0.6],
        Some(v) => {
            let pair: Vec<f64> = v
                .as_array()
                .map(|a| a.iter().filter_map(Value::as_f64).collect())
                .unwrap_or_default();
            match pair.as_slice() {
                [w, h] if w.is_finite() && h.is_finite() && *w > 0.0 && *h > 0.0 => [*w, *h],
                _ => {
                    return Err(format!(
                        "`size_m` must be [width, height] in metres > 0, found {}",
                        shown(v)
                    ))
                }
            }
        }
    };
    let height_m = match meta.get("height_m") {
        None | Some(Value::Null) => 2.2,
        Some(v) => v
            .as_f64()
            .filter(|h| h.is_finite())
            .ok_or_else(|| format!("`height_m` must be a finite number, found {}", shown(v)))?,
    };
    let occlusion = match meta.get("occlusion") {
        None | Some(Value::Null) => 0.0,
        Some(v) => v
            .as_f64()
            .filter(|o| o.is_finite() && (0.0..=0.9).contains(o))
            .ok_or_else(|| {
                format!(
                    "`occlusion` must be a share from 0 to 0.9, found {}",
                    shown(v)
                )
            })?,
    };
    Ok(SignFeature {
        id,
        x_m: point[0],
        y_m: point[1],
        level,
        facing_deg,
        cues,
        size_m,
        height_m,
        reading,
        source: meta.get("source").cloned(),
        occlusion,
    })
}

fn read_cues(v: &Value) -> Result<Vec<Cue>, String> {
    let arr = v.as_array().ok_or("must be a list of cue objects")?;
    arr.iter()
        .enumerate()
        .map(|(i, c)| serde_json::from_value::<Cue>(c.clone()).map_err(|e| format!("cue {i}: {e}")))
        .collect()
}
