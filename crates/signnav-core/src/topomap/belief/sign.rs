//! The sign update of the belief: a reading's cues weighed against the paths of the
//! plan from every hypothesis (see the parent module's "signs").

use super::{
    Belief, SignVerdict, CUE_MISREAD, DISCOUNTED_WEIGHT, PLAUSIBLE_SHARE, READING_JUNK,
    SUSPECT_AGREEMENT, SUSPECT_CONFIDENCE, YAW_BINS,
};
use crate::cue::{Cue, Direction};
use crate::geometry::bearing_difference_deg;

/// A cue's target seen from one node: see [`Belief::target_from_route`].
#[derive(Clone, Copy)]
struct TargetFrom {
    distance_m: f64,
    path_bearing_deg: Option<f64>,
    vertical: bool,
}

impl TargetFrom {
    const UNREACHABLE: TargetFrom = TargetFrom {
        distance_m: f64::INFINITY,
        path_bearing_deg: None,
        vertical: false,
    };
}

pub(super) struct PlaceBearings {
    distance: Vec<f64>,
    first_bearing: Vec<Option<Option<f64>>>,
}

impl Belief {
    /// A sign read at the current junction: cues with bearings in the odometry frame.
    pub fn sign_update(&mut self, cues: &[(Cue, Vec<f64>)]) -> SignVerdict {
        // Each cue's doors: the place it names, or every room of a range it names.
        // (doors, locational, bearings, up or down)
        let mut known: Vec<(Vec<usize>, bool, &Vec<f64>, i64)> = Vec::new();
        for (cue, bearings) in cues {
            if let Some(doors) = self.plan.cue_target_nodes(&cue.place) {
                known.push((
                    doors,
                    cue.dir.iter().any(|d| d == Direction::Locational),
                    bearings,
                    cue.dir.vertical_sense(),
                ));
            }
        }
        if known.is_empty() {
            return SignVerdict::NothingKnown;
        }
        for (doors, _, _, _) in &known {
            self.ensure_target(doors);
        }
        let confident = self.top().probability >= SUSPECT_CONFIDENCE;
        let before = self.prob.clone();
        let plausible_mass = PLAUSIBLE_SHARE * before.iter().copied().fold(0.0, f64::max);
        let mut best_plausible: f64 = 0.0;
        let mut likelihoods = vec![1.0; self.prob.len()];
        let (mut agreeing_mass, mut mass) = (0.0, 0.0);
        // Each cue's target from every route node: `at_nodes[k * route + r]`.
        let route = self.route.len();
        let at_nodes: Vec<TargetFrom> = known
            .iter()
            .flat_map(|(doors, _, _, sense)| self.target_from_route(doors, *sense))
            .collect();
        for r in 0..self.route.len() {
            for b in 0..YAW_BINS {
                let i = r * YAW_BINS + b;
                if self.prob[i] < 1e-15 {
                    continue;
                }
                let yaw = Self::yaw_deg(b);
                let mut l = 1.0;
                let mut agreeing = 0usize;
                for (k, &(_, locational, bearings, _)) in known.iter().enumerate() {
                    let TargetFrom {
                        distance_m: distance,
                        path_bearing_deg: path_bearing,
                        vertical,
                    } = at_nodes[k * route + r];
                    let agrees = if locational {
                        distance <= 15.0
                    } else if vertical {
                        true
                    } else {
                        match path_bearing {
                            Some(pb) => bearings
                                .iter()
                                .any(|&x| bearing_difference_deg(x + yaw, pb) <= 45.0),
                            None => false,
                        }
                    };
                    agreeing += usize::from(agrees);
                    l *= if agrees {
                        1.0 - CUE_MISREAD
                    } else {
                        CUE_MISREAD
                    };
                }
                let share = agreeing as f64 / known.len() as f64;
                agreeing_mass += before[i] * share;
                mass += before[i];
                if before[i] >= plausible_mass {
                    best_plausible = best_plausible.max(share);
                }
                likelihoods[i] = READING_JUNK + (1.0 - READING_JUNK) * l;
            }
        }
        let agreement = if mass > 0.0 {
            agreeing_mass / mass
        } else {
            1.0
        };
        if confident && known.len() >= 2 && agreement < SUSPECT_AGREEMENT {
            return SignVerdict::Suspect { agreement };
        }
        let discounted = !confident && known.len() >= 2 && best_plausible < SUSPECT_AGREEMENT;
        for (p, l) in self.prob.iter_mut().zip(&likelihoods) {
            *p *= if discounted {
                l.powf(DISCOUNTED_WEIGHT)
            } else {
                *l
            };
        }
        self.finish_update();
        if discounted {
            return SignVerdict::Discounted {
                best_agreement: best_plausible,
            };
        }
        SignVerdict::Applied { agreement }
    }

    fn ensure_target(&mut self, doors: &[usize]) {
        if !self.bearings.contains_key(doors) {
            let distance = self.plan.distances_to(doors);
            let first_bearing = vec![None; self.plan.nodes.len()];
            self.bearings.insert(
                doors.to_vec(),
                PlaceBearings {
                    distance,
                    first_bearing,
                },
            );
        }
    }

    /// From each route node (by route index): the walking distance to the nearest of
    /// `doors` (a cue's target), the bearing its path leaves at, and whether an up or
    /// down arrow (`sense`) fits it there (a lift or stairs that leads that way);
    /// `ensure_target` first. Path bearings are kept once worked out.
    fn target_from_route(&mut self, doors: &[usize], sense: i64) -> Vec<TargetFrom> {
        let plan = &self.plan;
        let Some(pb) = self.bearings.get_mut(doors) else {
            return vec![TargetFrom::UNREACHABLE; self.route.len()];
        };
        self.route
            .iter()
            .map(|&node| TargetFrom {
                distance_m: pb.distance[node],
                path_bearing_deg: *pb.first_bearing[node]
                    .get_or_insert_with(|| plan.path_bearing_deg(node, &pb.distance)),
                vertical: sense != 0
                    && plan.first_level_change(node, &pb.distance).signum() == sense,
            })
            .collect()
    }
}
