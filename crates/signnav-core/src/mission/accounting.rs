//! What a mission counts and reports: events as they happen, the scored trajectory and
//! path length (from the world's ground truth, never used to decide), belief samples and
//! the first localization, and the final report.

use super::report::{
    round3, spl, BeliefSample, EventKind, MissionEvent, MissionReport, StopReason,
};
use super::{round2, BeliefSnapshot, Mission, MissionOutcome};
use crate::bt::TreeRunner;
use crate::geometry::bearing_difference_deg;
use crate::topomap::belief::{Belief, Hypothesis, LOCALIZED_THRESHOLD};
use crate::world::{World, WorldRequest, WorldResponse};

impl<W: World> Mission<W> {
    /// Judges the run by the world's truth and writes the report.
    pub(super) fn finish(mut self, runner: TreeRunner, stop: StopReason) -> (MissionOutcome, W) {
        let goal_name = self.plan.places[self.goal_place].name.clone();
        // How far the world's truth puts the robot from the goal (infinite on another
        // level, or where the world has no truth).
        let off_goal_m = self.last_truth.map_or(f64::INFINITY, |p| {
            self.plan
                .namesake_access_nodes(self.goal_place)
                .iter()
                .map(|&n| {
                    let node = &self.plan.nodes[n];
                    if node.level == p.level {
                        p.distance_to(node.x_m, node.y_m)
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min)
        });
        let near_goal = off_goal_m <= self.config.success_radius_m;
        // An arrival the world does not confirm is no arrival, unless the world has no
        // truth to give (a robot): then the robot's own judgement, the plate it read. It
        // keys on the truth, not on the start being unknown: a simulated mission that was
        // not told its start is still judged by the world.
        let judged_by_robot = self.last_truth.is_none();
        let confirmed = near_goal || judged_by_robot;
        let success = self.arrived && confirmed && stop == StopReason::Arrived;
        let stop = match stop {
            StopReason::Arrived if self.arrived && !confirmed => StopReason::WrongArrival,
            StopReason::Arrived if !success => StopReason::GaveUp,
            other => other,
        };
        if stop == StopReason::WrongArrival {
            let where_ = if off_goal_m.is_finite() {
                format!("{off_goal_m:.1} m from it")
            } else {
                "on another level".to_string()
            };
            self.event(
                EventKind::Stopped,
                format!(
                    "wrong_arrival: the robot declared arrival at {goal_name:?}; the world's \
                     truth puts it {where_}"
                ),
            );
        }
        match stop {
            StopReason::Arrived => self.event(EventKind::Arrived, format!("at {goal_name:?}")),
            StopReason::GaveUp => {
                let why = self
                    .failure
                    .clone()
                    .unwrap_or_else(|| "the tree finished without arriving".into());
                self.event(EventKind::GaveUp, why)
            }
            // Said above, with how far off it was.
            StopReason::WrongArrival => {}
            other => self.event(EventKind::Stopped, other.as_str().to_string()),
        }
        let shortest = if self.config.start_known {
            self.shortest_travel_m
        } else {
            0.0
        };
        let report = MissionReport {
            map: self.plan.name.clone(),
            goal: self.config.goal.clone(),
            seed: self.config.seed,
            strategy: self.config.strategy.name().to_string(),
            perception: self.config.perception.clone(),
            start_node: if self.config.start_known {
                self.plan.nodes[self.config.start_node].id
            } else {
                -1
            },
            start_unknown: !self.config.start_known,
            judged_by_robot,
            success,
            stop_reason: stop,
            path_length_m: round3(self.path_length_m),
            shortest_path_m: round3(shortest),
            spl: if self.config.start_known {
                round3(spl(success, shortest, self.path_length_m))
            } else {
                0.0
            },
            sim_time_s: round3(self.t_s),
            ticks: runner.ticks(),
            signs_seen: self.seen.len(),
            signs_read: self.read.len(),
            parser_calls: self.parser_calls,
            localized_after_signs: self.localized_after_signs,
            localized_by: self.localized_by.map(str::to_string),
            localized_correctly: self.localized_correctly,
            belief: self.belief_samples,
            halted_actions: self.halted,
            outage_wait_s: round3(self.outage_wait_s),
            suspect_signs: self.suspect_signs.clone(),
            events: self.events,
            trajectory: self.trajectory,
            vlm: None,
            rendered: None,
            ros: None,
        };
        let mut runner = runner;
        let mut tick_log = runner.take_log();
        // Halts at the end of a run are logged after the last tick: stream them too.
        if !self.tick_log_sink.is_empty() {
            for e in tick_log.drain(..) {
                self.tick_log_sink.iter_mut().for_each(|sink| sink(&e));
            }
        }
        let outcome = MissionOutcome {
            report,
            recording: self.recording,
            tick_log,
            observations: self.observations,
            topomap: self.topomap.with_junctions(self.junctions),
            belief_snapshots: self.belief_snapshots,
            belief_cost: self.belief_cost,
        };
        (outcome, self.world)
    }

    pub(super) fn event(&mut self, kind: EventKind, detail: String) {
        let e = MissionEvent {
            t_s: round3(self.t_s),
            kind,
            detail,
        };
        self.progress.iter_mut().for_each(|p| p(&e));
        self.events.push(e);
    }

    pub(super) fn sample_truth(&mut self) {
        let (pose, travelled_m) = match self.call(WorldRequest::GroundTruth) {
            WorldResponse::GroundTruth { pose, travelled_m } => {
                (pose, travelled_m.filter(|t| t.is_finite() && *t >= 0.0))
            }
            _ => (None, None),
        };
        match travelled_m {
            // The world counts what it drove (a lift ride at its cost).
            Some(t) => self.path_length_m = t,
            None => {
                if let (Some(p), Some(last)) = (pose, self.last_truth) {
                    self.path_length_m += p.distance_to(last.x_m, last.y_m);
                }
            }
        }
        // Without a truth (a robot), the trajectory is the odometry's, in its own frame.
        if let Some(p) = pose.or(self.odometry) {
            if self.tick % 10 == 0 {
                self.trajectory
                    .push([round2(p.x_m), round2(p.y_m), p.level as f64]);
            }
        }
        self.last_truth = pose.or(self.last_truth);
    }

    /// Records the belief's top hypothesis when it changes, and the first localization.
    pub(super) fn after_belief_update(&mut self) {
        let Some(top) = self.belief.as_ref().map(Belief::top) else {
            return;
        };
        let key = (top.node_id, (top.yaw_deg / 10.0).round() as i64);
        self.truth_at_sample = None;
        let correct = self.hypothesis_correct(&top);
        if self.config.keep_belief_snapshots || !self.belief_mass_sink.is_empty() {
            if let Some(belief) = self.belief.as_ref() {
                let snapshot = BeliefSnapshot {
                    t_s: round3(self.t_s),
                    signs_read: self.read.len(),
                    node_mass: belief.node_mass(0.001),
                    true_pose: self.truth_at_sample,
                };
                self.belief_mass_sink
                    .iter_mut()
                    .for_each(|sink| sink(&snapshot));
                if self.config.keep_belief_snapshots {
                    self.belief_snapshots.push(snapshot);
                }
            }
        }
        if self.last_top != Some(key) {
            self.last_top = Some(key);
            self.event(
                EventKind::Belief,
                format!(
                    "top hypothesis node {} yaw {:.0} deg p {:.2}",
                    top.node_id, top.yaw_deg, top.probability
                ),
            );
        }
        let sample = BeliefSample {
            t_s: round3(self.t_s),
            signs_read: self.read.len(),
            top_node: top.node_id,
            yaw_deg: round3(top.yaw_deg),
            probability: round3(top.probability),
            correct,
        };
        self.belief_sink.iter_mut().for_each(|sink| sink(&sample));
        self.belief_samples.push(sample);
        if self.localized_after_signs.is_none() && top.probability >= LOCALIZED_THRESHOLD {
            self.localized_after_signs = Some(self.read.len());
            self.localized_by = Some(self.localizing_cue.unwrap_or("junctions"));
            self.localized_correctly = correct;
            self.event(
                EventKind::Localized,
                format!(
                    "at node {} after {} signs (p {:.2})",
                    top.node_id,
                    self.read.len(),
                    top.probability
                ),
            );
        }
    }

    /// Whether a hypothesis matches the ground truth (within 3 m and 45 degrees), where
    /// the world knows it. Used for scoring only, never for decisions.
    pub(super) fn hypothesis_correct(&mut self, top: &Hypothesis) -> Option<bool> {
        let truth = match self.call(WorldRequest::GroundTruth) {
            WorldResponse::GroundTruth { pose: Some(p), .. } => p,
            _ => return None,
        };
        self.truth_at_sample = Some(truth);
        let odometry = self.odometry?;
        let n = &self.plan.nodes[top.node];
        let true_yaw_deg = (truth.heading_rad - odometry.heading_rad).to_degrees();
        Some(
            n.level == truth.level
                && truth.distance_to(n.x_m, n.y_m) <= 3.0
                && bearing_difference_deg(top.yaw_deg, true_yaw_deg) <= 45.0,
        )
    }
}
