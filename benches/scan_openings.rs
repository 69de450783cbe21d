//! Accuracy and speed of corridor detection from laser scans (`perception::scan`) on
//! random junctions: 1 to 4 ways at random bearings (at least 50 degrees apart), widths
//! 1.4-3 m, 2 cm range noise, and a person-sized obstacle in a way half of the time; 720
//! rays. A junction counts as right when every way is found within 10 degrees and no
//! other is reported.
//!
//! `cargo bench --bench scan_openings` runs 2,000 junctions; under `cargo test`, 50.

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
        let scan = Scan {
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: std::f64::consts::TAU / 720.0,
            range_min_m: 0.05,
            range_max_m: 20.0,
            ranges_m: &ranges,
        };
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
}
