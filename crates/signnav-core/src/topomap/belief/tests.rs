//! Unit tests of the belief over floor-plan poses.

use super::*;
use crate::cue::Cue;
use crate::floorplan::{parse_floor_plan, DEFAULT_MAP_GEOJSON};

fn hospital() -> Arc<FloorPlan> {
    Arc::new(parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").unwrap())
}

/// Cues of a sign as the robot would read them with the odometry frame turned by
/// `yaw_deg` from the map.
fn observed(plan: &FloorPlan, sign_index: usize, yaw_deg: f64) -> Vec<(Cue, Vec<f64>)> {
    let sign = &plan.signs[sign_index];
    sign.cues
        .iter()
        .map(|c| {
            (
                c.clone(),
                c.dir.world_bearings_deg(sign.facing_deg - yaw_deg),
            )
        })
        .collect()
}

#[test]
fn exact_readings_never_rule_out_the_true_pose_and_localize() {
    let plan = hospital();
    let mut belief = Belief::uniform_on_level(Arc::clone(&plan), 0);
    let yaw = 40.0;
    // Signs 0 and 2 stand at node 2 and node 7 of the hospital (ids 2 and 7).
    let n2 = plan.node_index(2).unwrap();
    let n7 = plan.node_index(7).unwrap();
    let openings = |n: usize| -> Vec<SeenOpening> {
        plan.outgoing_walkable(n)
            .into_iter()
            .map(|e| SeenOpening {
                bearing_deg: plan.edge_bearing_deg(e).map(|b| wrap_deg(b - yaw)),
                level_change: 0,
            })
            .collect()
    };
    belief.openings_update(&openings(n2));
    belief.sign_update(&observed(&plan, 0, yaw));
    assert!(belief.probability_of(n2, yaw) > 1e-6);
    let (a, b) = (&plan.nodes[n2], &plan.nodes[n7]);
    let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
    let r = (-yaw).to_radians();
    belief.motion_update(
        [dx * r.cos() - dy * r.sin(), dx * r.sin() + dy * r.cos()],
        0,
    );
    belief.sign_update(&observed(&plan, 2, yaw));
    let top = belief.top();
    assert_eq!(top.node, n7, "{top:?}");
    assert!(bearing_difference_deg(top.yaw_deg, yaw) <= 10.0, "{top:?}");
    assert!(top.probability > LOCALIZED_THRESHOLD, "{top:?}");
    assert!((belief.total() - 1.0).abs() < 1e-9);
}

#[test]
fn a_sign_the_plan_contradicts_where_the_robot_surely_is_is_suspect_and_left_out() {
    let plan = hospital();
    // Sign 0 stands at node 2: the robot is sure it is there, odometry turned 30 deg.
    let n2 = plan.node_index(2).unwrap();
    let yaw = 30.0;
    let mut belief = Belief::known(Arc::clone(&plan), n2, yaw);
    let truthful = belief.sign_update(&observed(&plan, 0, yaw));
    assert!(
        matches!(truthful, SignVerdict::Applied { agreement } if agreement > 0.6),
        "{truthful:?}"
    );
    let before = belief.probability_of(n2, yaw);
    // The same board after a renovation: every arrow turned round.
    let lying: Vec<(Cue, Vec<f64>)> = observed(&plan, 0, yaw)
        .into_iter()
        .map(|(c, b)| (c, b.iter().map(|x| wrap_deg(x + 180.0)).collect()))
        .collect();
    let verdict = belief.sign_update(&lying);
    assert!(
        matches!(verdict, SignVerdict::Suspect { agreement } if agreement < SUSPECT_AGREEMENT),
        "{verdict:?}"
    );
    assert_eq!(
        belief.probability_of(n2, yaw),
        before,
        "a suspect board moved the belief"
    );
    // Not sure of the pose: the same reading is weighed in, not judged.
    let mut unsure = Belief::uniform_on_level(Arc::clone(&plan), 0);
    assert!(matches!(
        unsure.sign_update(&lying),
        SignVerdict::Applied { .. }
    ));
}

#[test]
fn a_board_that_disagrees_with_every_pose_the_evidence_left_is_discounted() {
    let plan = hospital();
    let n2 = plan.node_index(2).unwrap();
    let mut belief = Belief::uniform_on_level(Arc::clone(&plan), 0);
    // A first board narrows the pose without making the robot sure of it.
    let first = belief.sign_update(&observed(&plan, 0, 0.0));
    assert!(matches!(first, SignVerdict::Applied { .. }), "{first:?}");
    assert!(belief.top().probability < SUSPECT_CONFIDENCE);
    let true_mass = belief.probability_of(n2, 0.0);
    let top_before = belief.top();
    // A board with every arrow turned round: no pose still plausible agrees with it.
    let lying: Vec<(Cue, Vec<f64>)> = observed(&plan, 0, 0.0)
        .into_iter()
        .map(|(c, b)| (c, b.iter().map(|x| wrap_deg(x + 180.0)).collect()))
        .collect();
    let verdict = belief.sign_update(&lying);
    assert!(
        matches!(verdict, SignVerdict::Discounted { best_agreement } if best_agreement < SUSPECT_AGREEMENT),
        "{verdict:?}"
    );
    // Weighed in weakly: the true pose keeps most of its mass.
    let after = belief.probability_of(n2, 0.0);
    assert!(
        after > true_mass * 0.5,
        "{top_before:?} {true_mass} -> {:?} {after}",
        belief.top()
    );
    // From a uniform belief every pose is plausible, the true one agrees: applied.
    let mut fresh = Belief::uniform_on_level(Arc::clone(&plan), 0);
    assert!(matches!(
        fresh.sign_update(&lying),
        SignVerdict::Applied { .. }
    ));
}

#[test]
fn one_garbage_reading_does_not_destroy_the_true_hypothesis() {
    let plan = hospital();
    let mut belief = Belief::uniform_on_level(Arc::clone(&plan), 0);
    let n2 = plan.node_index(2).unwrap();
    belief.sign_update(&observed(&plan, 0, 0.0));
    belief.sign_update(&observed(&plan, 1, 0.0));
    let before = belief.probability_of(n2, 0.0);
    // Every arrow reversed.
    let garbage: Vec<(Cue, Vec<f64>)> = observed(&plan, 0, 0.0)
        .into_iter()
        .map(|(c, b)| (c, b.iter().map(|x| x + 180.0).collect()))
        .collect();
    belief.sign_update(&garbage);
    let after = belief.probability_of(n2, 0.0);
    assert!(after > before * 1e-3, "{before} -> {after}");
    // One more good reading brings it back.
    belief.sign_update(&observed(&plan, 0, 0.0));
    belief.sign_update(&observed(&plan, 1, 0.0));
    let recovered = belief.probability_of(n2, 0.0);
    assert!(
        recovered > before * 0.5,
        "{before} -> {after} -> {recovered}"
    );
}

/// The motion update leaves out moves whose weight is below exp(-50) of their mass; what
/// it leaves out must be below rounding next to what it keeps, on a generated building
/// and for short, long and odd moves.
#[test]
fn leaving_out_negligible_moves_changes_no_cell_beyond_rounding() {
    use crate::floorplan::generate::{generate, GenerateOptions};
    let mut options = GenerateOptions::mixed(4242);
    options.junctions = options.junctions.min(300);
    let text = generate(&options).unwrap().to_string();
    let plan = Arc::new(parse_floor_plan(&text, "generated").unwrap());
    let mut belief = Belief::uniform(Arc::clone(&plan));
    belief.openings_update(&[SeenOpening::corridor(0.0), SeenOpening::corridor(90.0)]);
    for odom_delta in [[0.3, 0.1], [6.0, 0.0], [-11.5, 7.25], [40.0, 3.0]] {
        let length_m = f64::hypot(odom_delta[0], odom_delta[1]);
        let sigma = STOP_SIGMA_M + DRIFT_SIGMA_PER_M * length_m;
        let two_sigma2 = 2.0 * sigma * sigma;
        let turned: [[f64; 2]; YAW_BINS] = std::array::from_fn(|b| {
            let (x, y) = Transform::<Map, Odom>::new(0.0, 0.0, Belief::yaw_deg(b).to_radians())
                .direction(odom_delta[0], odom_delta[1]);
            [x, y]
        });
        let motion = Motion {
            turned: &turned,
            length_m,
            level_change: 0,
            two_sigma2,
        };
        let kept = belief.moved(&motion, MOTION_NEGLIGIBLE * two_sigma2);
        let all = belief.moved(&motion, f64::INFINITY);
        let most_moves = belief.moves_into.iter().map(Vec::len).max().unwrap_or(0) as f64;
        let bound = most_moves * (-MOTION_NEGLIGIBLE).exp();
        let mut left_out = 0usize;
        for (k, a) in kept.iter().zip(&all) {
            assert!(a - k >= 0.0 && a - k <= bound, "{odom_delta:?}: {k} vs {a}");
            left_out += usize::from(a != k);
        }
        // Something was left out for the long moves (else the test proves nothing).
        if length_m > 10.0 {
            assert!(left_out > 0, "{odom_delta:?}: nothing left out");
        }
    }
}
