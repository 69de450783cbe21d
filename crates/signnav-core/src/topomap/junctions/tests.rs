//! Unit tests of the junction memory: recognition under drift, loop closure, frontier search.

use super::*;

fn pose(x: f64, y: f64, heading_deg: f64) -> Pose2 {
    Pose2 {
        x_m: x,
        y_m: y,
        heading_rad: heading_deg.to_radians(),
        level: 0,
    }
}

fn openings(bearings: &[f64]) -> Vec<Opening> {
    bearings
        .iter()
        .enumerate()
        .map(|(i, &b)| Opening {
            handle: i as u64,
            bearing_deg: Some(b),
            width_m: 2.0,
            level_change: 0,
        })
        .collect()
}

#[test]
fn a_junction_is_recognised_despite_drift_and_a_missed_opening() {
    let mut m = JunctionMemory::default();
    let a = m.arrive(
        &pose(0.0, 0.0, 0.0),
        &openings(&[0.0, 90.0, 180.0]),
        None,
        None,
    );
    assert!(!a.recognised);
    m.mark_taken(a.junction, a.ways[0]);
    let b = m.arrive(
        &pose(20.0, 0.0, 0.0),
        &openings(&[180.0, 90.0]),
        Some((a.junction, a.ways[0])),
        None,
    );
    assert_ne!(b.junction, a.junction);
    // The way back from b leads to a, and a's way 0 leads to b.
    let back = b.ways[0];
    assert_eq!(
        m.get(b.junction).unwrap().ways[back].leads_to,
        Some(a.junction)
    );
    assert_eq!(
        m.get(a.junction).unwrap().ways[a.ways[0]].leads_to,
        Some(b.junction)
    );
    m.mark_taken(b.junction, back);
    // Back at a with 1.5 m of drift, 8 degrees of heading error, and the 90-degree
    // corridor missed.
    let again = m.arrive(
        &pose(1.2, -0.9, 188.0),
        &openings(&[8.0, 172.0]),
        Some((b.junction, back)),
        None,
    );
    assert!(again.recognised);
    assert_eq!(again.junction, a.junction);
    assert_eq!(m.junctions.len(), 2);
}

#[test]
fn a_back_link_put_on_the_wrong_twin_way_is_undone_by_driving_the_other() {
    // d (a door on the corridor's line) --> j, where two ways leave west at one
    // bearing: back to d, and on down the corridor.
    let mut m = JunctionMemory::default();
    let d = m.arrive(&pose(-6.0, 0.0, 0.0), &openings(&[0.0]), None, None);
    m.mark_taken(d.junction, d.ways[0]);
    let j = m.arrive(
        &pose(0.0, 0.0, 0.0),
        &openings(&[179.0, 181.0]),
        Some((d.junction, d.ways[0])),
        None,
    );
    let ways = |m: &JunctionMemory| m.get(j.junction).unwrap().ways.clone();
    let inferred: Vec<usize> = (0..2)
        .filter(|&w| ways(&m)[j.ways[w]].leads_to == Some(d.junction))
        .collect();
    assert_eq!(inferred.len(), 1, "one way is guessed to lead back");
    // The robot takes the other way and, the two looking alike, arrives at d anyway.
    let other = j.ways[1 - inferred[0]];
    m.mark_taken(j.junction, other);
    m.arrive(
        &pose(-6.0, 0.0, std::f64::consts::PI),
        &openings(&[0.0]),
        Some((j.junction, other)),
        None,
    );
    // The guess is undone: the first way is unknown again, so it will be tried.
    let after = ways(&m);
    assert_eq!(after[other].leads_to, Some(d.junction));
    assert!(
        JunctionMemory::is_fresh(&after[j.ways[inferred[0]]]),
        "{after:?}"
    );
}

#[test]
fn look_alike_ways_that_all_led_back_are_tried_again_a_few_times() {
    let way = |bearing: f64, leads_to: Option<usize>, taken: u32| Way {
        bearing_deg: Some(bearing),
        level_change: 0,
        taken,
        blocked: false,
        blocked_on_visit: 0,
        leads_to,
        inferred: false,
    };
    let mut j = Junction {
        id: 0,
        x_m: 0.0,
        y_m: 0.0,
        level: 0,
        ways: vec![
            way(178.0, Some(1), 1),
            way(182.0, Some(1), 1),
            way(0.0, Some(2), 1),
        ],
        visits: 2,
        odometer_m: 0.0,
        plan_node: None,
    };
    // Both west ways led to junction 1: which one the robot took cannot be told, so
    // they stay open; the east way, alone at its bearing, is explored.
    assert!(j.is_open_way(0) && j.is_open_way(1));
    assert!(!j.is_open_way(2));
    // After four tries between them they count as explored.
    j.ways[0].taken = 2;
    j.ways[1].taken = 2;
    assert!(!j.is_open_way(0) && !j.is_open_way(1));
    // Twins that led to different places are resolved at once.
    j.ways[0].taken = 1;
    j.ways[1] = way(182.0, Some(3), 1);
    assert!(!j.is_open_way(0) && !j.is_open_way(1));
}

#[test]
fn a_different_signature_nearby_is_a_new_junction() {
    let mut m = JunctionMemory::default();
    let a = m.arrive(&pose(0.0, 0.0, 0.0), &openings(&[0.0, 180.0]), None, None);
    let b = m.arrive(
        &pose(1.0, 0.0, 0.0),
        &openings(&[45.0, 135.0, -90.0]),
        Some((a.junction, a.ways[0])),
        None,
    );
    assert!(!b.recognised);
}

#[test]
fn the_frontier_is_reached_over_known_ways() {
    let mut m = JunctionMemory::default();
    // a --0--> b (dead end), and a still has a fresh way at 90.
    let a = m.arrive(&pose(0.0, 0.0, 0.0), &openings(&[0.0, 90.0]), None, None);
    m.mark_taken(a.junction, a.ways[0]);
    let b = m.arrive(
        &pose(10.0, 0.0, 0.0),
        &openings(&[180.0]),
        Some((a.junction, a.ways[0])),
        None,
    );
    assert!(!JunctionMemory::is_fresh(
        &m.get(b.junction).unwrap().ways[b.ways[0]]
    ));
    assert_eq!(m.way_to_frontier(b.junction, |_| true), Some(b.ways[0]));
    // Nothing fresh anywhere once a's second way is blocked.
    m.mark_blocked(a.junction, a.ways[1]);
    assert_eq!(m.way_to_frontier(b.junction, |_| true), None);
}
