//! Accuracy and speed of corridor detection from laser scans (`perception::scan`) on
//! random junctions: 1 to 4 ways at random bearings (at least 50 degrees apart), widths
//! 1.4-3 m, 2 cm range noise, and a person-sized obstacle in a way half of the time; 720
//! rays. A junction counts as right when every way is found within 10 degrees and no
//! other is reported.
//!
//! Then the same reader on real floor plans: at every route node, a scan ray-cast in the
//! plan's corridors (`sim::corridors`, 2 m wide, the simulated laser's noise), its ways
//! paired with the plan's edges as the simulator pairs them: the share of edges seen, the
//! ways with no edge, and why edges were missed (shorter than the reader's open range,
//! or leaving within 30 degrees of another edge).
//!
//! `cargo bench --bench scan_openings` runs 2,000 junctions and every map in `maps/` and
//! the NUS campus graph; under `cargo test`, 50 junctions and the hospital.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use signnav::geometry::bearing_difference_deg;
use signnav::perception::scan::{junction_walls, ray_cast_scan, read_scan, Scan, ScanSettings};
use std::time::Instant;

fn main() {
    let benchmarking = std::env::args().any(|a| a == "--bench");
    let junctions = if benchmarking { 2_000 } else { 50 };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let settings = ScanSettings::default();
    let (mut right, mut ways_total, mut ways_found, mut spurious) =
        (0usize, 0usize, 0usize, 0usize);
    let mut times_us = Vec::new();
    for _ in 0..junctions {
        let count = rng.random_range(1..=4usize);
        let mut bearings: Vec<f64> = Vec::new();
        while bearings.len() < count {
            let b = rng.random_range(-180.0..180.0);
            if bearings
                .iter()
                .all(|&o| bearing_difference_deg(o, b) >= 50.0)
            {
                bearings.push(b);
            }
        }
        let width = rng.random_range(1.4..3.0);
        let mut walls = junction_walls(&bearings, width, 12.0);
        if rng.random_bool(0.5) {
            let r = bearings[0].to_radians();
            let d = rng.random_range(1.8..2.8);
            let (cx, cy) = (d * r.cos(), d * r.sin());
            let (nx, ny) = (-r.sin() * 0.25, r.cos() * 0.25);
            walls.push([[cx - nx, cy - ny], [cx + nx, cy + ny]]);
        }
        let mut ranges = ray_cast_scan(&walls, 0.0, 0.0, 0.0, 720, 20.0);
        for r in &mut ranges {
            if r.is_finite() {
                *r += (rng.random::<f32>() - 0.5) * 0.04;
            }
        }
        let scan = Scan::all_round(&ranges, 20.0);
        let t = Instant::now();
        let reading = read_scan(&scan, &settings);
        times_us.push(t.elapsed().as_secs_f64() * 1e6);
        let found = bearings
            .iter()
            .filter(|&&b| {
                reading
                    .openings
                    .iter()
                    .any(|o| bearing_difference_deg(o.bearing_deg, b) <= 10.0)
            })
            .count();
        ways_total += bearings.len();
        ways_found += found;
        spurious += reading.openings.len().saturating_sub(found);
        let ok = found == bearings.len() && reading.openings.len() == bearings.len();
        right += usize::from(ok);
        if !ok && std::env::var_os("SCAN_DEBUG").is_some() {
            eprintln!(
                "{bearings:?} w {width:.2}: {:?}",
                reading
                    .openings
                    .iter()
                    .map(|o| (o.bearing_deg.round(), (o.width_m * 10.0).round() / 10.0))
                    .collect::<Vec<_>>()
            );
        }
    }
    times_us.sort_by(f64::total_cmp);
    println!(
        "{junctions} junctions: {:.3} right, ways found {:.3}, spurious ways per junction {:.3}, median {:.1} us per scan",
        right as f64 / junctions as f64,
        ways_found as f64 / ways_total as f64,
        spurious as f64 / junctions as f64,
        times_us[times_us.len() / 2]
    );
    let mut plans = vec!["maps/hospital.geojson"];
    if benchmarking {
        plans.extend([
            "maps/campus.geojson",
            "maps/mall.geojson",
            "fixtures/nus_navgraph.geojson",
        ]);
    }
    for path in plans {
        on_floor_plan(path, &mut rng);
    }
}

fn on_floor_plan(path: &str, rng: &mut ChaCha8Rng) {
    use signnav::sim::corridors::{CorridorSpace, DEFAULT_CORRIDOR_WIDTH_M};
    use signnav::sim::sensors::{laser_scan, openings_from_scan};
    let plan = match signnav::floorplan::load_floor_plan_file(std::path::Path::new(path)) {
        Ok(p) => p,
        Err(e) => {
            println!("{path}: {e}");
            return;
        }
    };
    let space = CorridorSpace::from_plan(&plan, DEFAULT_CORRIDOR_WIDTH_M);
    let (mut nodes, mut right, mut edges, mut seen, mut false_ways) = (0, 0, 0, 0, 0);
    let (mut missed_short, mut missed_shared, mut missed_other) = (0, 0, 0);
    for node in (0..plan.nodes.len()).filter(|&n| plan.is_route_node(n)) {
        let n = &plan.nodes[node];
        let truth: Vec<_> = signnav::sim::on_plan::openings(&plan, node, 0.0)
            .into_iter()
            .filter(|(_, o)| o.level_change == 0)
            .collect();
        if truth.is_empty() {
            continue;
        }
        let at = signnav::geometry::Pose2 {
            x_m: n.x_m,
            y_m: n.y_m,
            heading_rad: 0.0,
            level: n.level,
        };
        let ranges = laser_scan(&space, &at, rng);
        let shown = openings_from_scan(&truth, &ranges, 0.0);
        nodes += 1;
        edges += truth.len();
        let paired: Vec<usize> = shown.iter().filter_map(|(e, _)| *e).collect();
        seen += paired.len();
        false_ways += shown.iter().filter(|(e, _)| e.is_none()).count();
        let exact = paired.len() == truth.len() && paired.len() == shown.len();
        right += usize::from(exact);
        if !exact && std::env::var_os("SCAN_DEBUG").is_some() {
            let bearings = |v: Vec<Option<f64>>| {
                v.into_iter()
                    .map(|b| b.map_or(f64::NAN, |b| b.round()))
                    .collect::<Vec<_>>()
            };
            eprintln!(
                "node {} ({:.1}, {:.1}): edges {:?}, ways {:?}",
                n.id,
                n.x_m,
                n.y_m,
                bearings(truth.iter().map(|(_, o)| o.bearing_deg).collect()),
                shown
                    .iter()
                    .map(|(e, o)| (
                        e.is_some(),
                        o.bearing_deg.map(|b| b.round()),
                        (o.width_m * 10.0).round() / 10.0
                    ))
                    .collect::<Vec<_>>()
            );
        }
        for (e, o) in &truth {
            if paired.contains(e) {
                continue;
            }
            let shared = truth.iter().any(|(f, p)| {
                f != e
                    && matches!((o.bearing_deg, p.bearing_deg), (Some(a), Some(b)) if bearing_difference_deg(a, b) < 30.0)
            });
            if plan.edges[*e].cost_m < 3.0 {
                missed_short += 1;
            } else if shared {
                missed_shared += 1;
            } else {
                missed_other += 1;
            }
        }
    }
    println!(
        "{}: {nodes} route nodes, {:.3} read exactly; edges seen {:.3} ({seen}/{edges}); missed: {missed_short} shorter than 3 m, {missed_shared} within 30 deg of another, {missed_other} other; {false_ways} ways with no edge",
        plan.name,
        right as f64 / nodes.max(1) as f64,
        seen as f64 / edges.max(1) as f64,
    );
}
