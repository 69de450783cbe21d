//! Unit tests of corridors from a laser scan.

use super::*;
use crate::geometry::bearing_difference_deg;

fn read(walls: &[[[f64; 2]; 2]]) -> ScanReading {
    let ranges = ray_cast_scan(walls, 0.0, 0.0, 0.0, 720, 20.0);
    read_scan(&Scan::all_round(&ranges, 20.0), &ScanSettings::default())
}

fn assert_ways(reading: &ScanReading, want: &[f64]) {
    assert_eq!(reading.openings.len(), want.len(), "{reading:?}");
    for &w in want {
        assert!(
            reading
                .openings
                .iter()
                .any(|o| bearing_difference_deg(o.bearing_deg, w) <= 5.0),
            "no way at {w}: {reading:?}"
        );
    }
}

#[test]
fn t_x_and_l_junctions_and_dead_ends() {
    let t = read(&junction_walls(&[0.0, 90.0, 180.0], 2.0, 10.0));
    assert!(t.at_junction);
    assert_ways(&t, &[0.0, 90.0, 180.0]);
    for o in &t.openings {
        assert!((o.width_m - 2.0).abs() < 0.5, "{o:?}");
    }
    let x = read(&junction_walls(&[0.0, 90.0, 180.0, -90.0], 2.5, 12.0));
    assert!(x.at_junction);
    assert_ways(&x, &[0.0, 90.0, 180.0, -90.0]);
    let l = read(&junction_walls(&[0.0, 90.0], 2.0, 10.0));
    assert!(l.at_junction, "an L turn is a junction");
    assert_ways(&l, &[0.0, 90.0]);
    let dead = read(&junction_walls(&[0.0], 2.0, 10.0));
    assert!(dead.at_junction, "a dead end is a junction");
    assert_ways(&dead, &[0.0]);
    let y = read(&junction_walls(&[-30.0, 30.0, 180.0], 2.0, 10.0));
    assert_ways(&y, &[-30.0, 30.0, 180.0]);
}

#[test]
fn a_plain_corridor_is_not_a_junction_but_a_door_in_its_wall_is() {
    let corridor = read(&junction_walls(&[0.0, 180.0], 2.0, 10.0));
    assert!(!corridor.at_junction, "{corridor:?}");
    assert_ways(&corridor, &[0.0, 180.0]);
    // A 1 m door in the left wall, into a room 4 m deep.
    let walls = vec![
        [[-10.0, 1.0], [-0.5, 1.0]],
        [[0.5, 1.0], [10.0, 1.0]],
        [[-10.0, -1.0], [10.0, -1.0]],
        [[-0.5, 1.0], [-0.5, 5.0]],
        [[0.5, 1.0], [0.5, 5.0]],
        [[-0.5, 5.0], [0.5, 5.0]],
        [[-10.0, 1.0], [-10.0, -1.0]],
        [[10.0, 1.0], [10.0, -1.0]],
    ];
    let door = read(&walls);
    assert!(door.at_junction, "{door:?}");
    assert_ways(&door, &[0.0, 90.0, 180.0]);
    let d = door
        .openings
        .iter()
        .find(|o| bearing_difference_deg(o.bearing_deg, 90.0) <= 5.0)
        .unwrap();
    assert!((d.width_m - 1.0).abs() < 0.3, "{d:?}");
}

#[test]
fn a_person_in_a_corridor_does_not_split_it() {
    let mut walls = junction_walls(&[0.0, 90.0, 180.0], 2.0, 10.0);
    // A person (0.5 m across) 2.2 m down the first corridor, close enough to block
    // the rays that hit them.
    walls.push([[2.2, -0.25], [2.2, 0.25]]);
    let reading = read(&walls);
    assert_ways(&reading, &[0.0, 90.0, 180.0]);
    // Without the clutter rule the person would split the corridor in two.
    let ranges = ray_cast_scan(&walls, 0.0, 0.0, 0.0, 720, 20.0);
    let scan = Scan::all_round(&ranges, 20.0);
    let strict = ScanSettings {
        clutter_max_m: 0.0,
        same_way_deg: 0.0,
        min_width_m: 0.1,
        ..ScanSettings::default()
    };
    assert_ne!(read_scan(&scan, &strict).openings.len(), 3);
}

#[test]
fn dropouts_do_not_cut_a_way_in_two_but_a_long_silent_gap_is_no_way() {
    let walls = junction_walls(&[0.0, 90.0, 180.0], 2.0, 10.0);
    let mut ranges = ray_cast_scan(&walls, 0.0, 0.0, 0.0, 720, 20.0);
    // Rays 0.5 deg apart from straight behind: 360 is straight ahead. One dropout in
    // the mouth of the way ahead, three in the way left, one at a wall.
    for i in [360, 540, 541, 542, 100] {
        ranges[i] = f32::NAN;
    }
    let scan = |ranges: &[f32]| read_scan(&Scan::all_round(ranges, 20.0), &ScanSettings::default());
    assert_ways(&scan(&ranges), &[0.0, 90.0, 180.0]);
    // A wall the laser cannot see (glass) returns nothing over many rays: closed.
    let mut glass = ray_cast_scan(
        &junction_walls(&[0.0, 180.0], 2.0, 10.0),
        0.0,
        0.0,
        0.0,
        720,
        20.0,
    );
    for r in &mut glass[480..600] {
        *r = 0.0;
    }
    let read = scan(&glass);
    assert_ways(&read, &[0.0, 180.0]);
    assert!(!read.at_junction, "{read:?}");
}

#[test]
fn an_open_atrium_is_ways_all_round() {
    // Walls 15 m away on three sides only.
    let walls = vec![[[15.0, -15.0], [15.0, 15.0]], [[-15.0, 15.0], [15.0, 15.0]]];
    let reading = read(&walls);
    assert!(reading.at_junction);
    assert!(reading.openings.len() >= 3, "{reading:?}");
}

#[test]
fn bad_scans_give_nothing_and_never_panic() {
    let nan = [f32::NAN; 10];
    for ranges in [&[][..], &[1.0f32, 2.0][..], &nan[..]] {
        let scan = Scan {
            angle_min_rad: 0.0,
            angle_increment_rad: 0.1,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: ranges,
        };
        let r = read_scan(&scan, &ScanSettings::default());
        assert!(r.openings.is_empty() || ranges.len() >= 3, "{r:?}");
    }
    let ranges = [5.0f32; 100];
    let scan = Scan {
        angle_min_rad: 0.0,
        angle_increment_rad: f64::NAN,
        range_min_m: 0.1,
        range_max_m: 10.0,
        ranges_m: &ranges,
    };
    assert!(read_scan(&scan, &ScanSettings::default())
        .openings
        .is_empty());
}
