//! How the simulated robot moves: along the plan's edges (taking an opening, time by
//! each edge's travel), straight servo detours and the way back, with the odometry
//! drifting by the sensor model as the true pose moves. Faults that stop or block a drive
//! (`sim::faults`) are met here.

use super::*;

/// A corridor going on within this of the robot's heading past a junction is "straight
/// on": where there is one, a missed junction is driven through.
const STRAIGHT_ON_DEG: f64 = 25.0;
/// Edges leaving a junction this close in bearing lie along one line: one corridor to a
/// laser (`edge_on_the_line`).
const ON_THE_LINE_DEG: f64 = 5.0;
/// The robot stops at a junction it expects this far short of where it expects it.
const EXPECTED_JUNCTION_SLACK_M: f64 = 1.0;

/// How fast the robot turns on the spot (a quarter turn a second).
const TURN_RATE_RADPS: f64 = std::f64::consts::FRAC_PI_2;

impl SimWorld {
    /// Moves the true pose to `(x, y)` and the odometry by the same motion, with drift.
    pub(super) fn move_to(&mut self, x_m: f64, y_m: f64, heading_rad: f64, level: i64) {
        let step = self.pose.distance_to(x_m, y_m);
        self.travelled_m += step;
        let turn = wrap_rad(heading_rad - self.pose.heading_rad);
        let (mut odo_step, mut odo_turn) = (step * self.odometry_scale, turn);
        if let Some(noise) = self.config.odometry_noise {
            odo_step += gaussian(&mut self.rng) * noise.distance_fraction * step;
            odo_turn += gaussian(&mut self.rng) * noise.heading_deg_per_m.to_radians() * step;
        }
        self.odometry.heading_rad = wrap_rad(self.odometry.heading_rad + odo_turn);
        self.odometry.x_m += odo_step * self.odometry.heading_rad.cos();
        self.odometry.y_m += odo_step * self.odometry.heading_rad.sin();
        // The robot knows the level changes it made (it rode the lift), not the level.
        self.odometry.level = level - self.start_level;
        self.pose = Pose2 {
            x_m,
            y_m,
            heading_rad,
            level,
        };
    }

    pub(super) fn drive(&mut self, command: &MotionCommand, dt_s: f64) -> MotionStatus {
        let reach_m = self.config.speed_mps * dt_s.max(0.0);
        match *command {
            MotionCommand::TakeOpening { opening, expect_m } => {
                let edge = match self.handles.resolve(&self.on_graph, opening) {
                    Ok(edge) => edge,
                    Err(refused) => {
                        return MotionStatus::Blocked {
                            reason: refused.to_string(),
                        }
                    }
                };
                let edge = match self.on_graph {
                    PlanPosition::Node(_) => self.edge_on_the_line(edge, expect_m),
                    _ => edge,
                };
                let plan = Arc::clone(&self.plan);
                let Some(e) = plan.edges.get(edge).filter(|e| e.walkable) else {
                    return MotionStatus::Blocked {
                        reason: "that opening is not walkable".into(),
                    };
                };
                if self.close_corridor_if_due(edge) {
                    return MotionStatus::Blocked {
                        reason: "the corridor through that opening is closed (a fire door)".into(),
                    };
                }
                if self.config.blocked_edges.contains(&edge) {
                    return MotionStatus::Blocked {
                        reason: "the corridor through that opening is blocked".into(),
                    };
                }
                let along = match self.on_graph {
                    PlanPosition::Edge { along_m, .. } => along_m,
                    _ => {
                        self.corridor_run_m = 0.0;
                        0.0
                    }
                };
                // Time and distance run on the edge's travel (its cost where that is more
                // than its length), so a lift with a cost but no length takes time, and
                // SPL compares the same lengths (`FloorPlan::travel_m`).
                let length = FloorPlan::travel_m(e).max(1e-6);
                let geometric = polyline_length(&e.points);
                let new_along = (along + reach_m).min(length);
                let (p, bearing) = point_along(&e.points, new_along / length * geometric);
                let end = self.plan.edge_end(edge);
                let heading = if geometric > 0.05 {
                    bearing
                } else {
                    self.pose.heading_rad
                };
                let level = if new_along >= length {
                    self.plan.nodes[end].level
                } else {
                    self.pose.level
                };
                self.move_to(p[0], p[1], heading, level);
                // Travel beyond the geometry (a lift's cost) is counted as it is spent, so a
                // mission ending part-way along an edge counts the part it drove.
                self.travelled_m += (new_along - along) * (1.0 - geometric / length).max(0.0);
                if new_along >= length {
                    let run_m = self.corridor_run_m + length;
                    if let Some(next) = self.unnoticed_continuation(edge, end, run_m, expect_m) {
                        // The robot's sensors did not notice this junction: it drives on
                        // along the corridor, on the same handle.
                        self.corridor_run_m = run_m;
                        self.junctions_passed += 1;
                        self.on_graph = PlanPosition::Edge {
                            edge: next,
                            along_m: 0.0,
                        };
                        self.handles.walk(opening, next);
                        return MotionStatus::Running;
                    }
                    self.corridor_run_m = 0.0;
                    self.on_graph = PlanPosition::Node(end);
                    self.handles.moved_on();
                    MotionStatus::Done {
                        used_s: (length - along) / self.config.speed_mps,
                    }
                } else {
                    self.on_graph = PlanPosition::Edge {
                        edge,
                        along_m: new_along,
                    };
                    self.handles.walk(opening, edge);
                    MotionStatus::Running
                }
            }
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => {
                if !(x_m.is_finite() && y_m.is_finite() && heading_rad.is_finite()) {
                    return MotionStatus::Blocked {
                        reason: "the target pose is not finite".into(),
                    };
                }
                // The target is in the odometry frame: place it relative to where the robot
                // believes it is, as a real controller driving on odometry would.
                let rot = self.odometry.heading_rad - self.pose.heading_rad;
                let (target_x, target_y) = self.map_from_odometry_xy(x_m, y_m);
                if let Some(around) = self.on_graph.around(&self.plan) {
                    self.rejoin_candidates =
                        crate::sim::on_plan::rejoin_candidates(&self.plan, &around);
                }
                self.on_graph = PlanPosition::OffGraph;
                self.handles.moved_on();
                self.straight_line(target_x, target_y, Some(heading_rad - rot), reach_m)
            }
            MotionCommand::Turn { heading_rad } => {
                if !heading_rad.is_finite() {
                    return MotionStatus::Blocked {
                        reason: "the target heading is not finite".into(),
                    };
                }
                // The heading is in the odometry frame: turn until odometry says so.
                let error = wrap_rad(heading_rad - self.odometry.heading_rad);
                let step = TURN_RATE_RADPS * dt_s.max(0.0);
                let (x, y, level) = (self.pose.x_m, self.pose.y_m, self.pose.level);
                if error.abs() <= step {
                    self.move_to(x, y, wrap_rad(self.pose.heading_rad + error), level);
                    // Standing still, the camera's next frame shows where it looks now
                    // (the last one may be from the middle of the turn).
                    if let Some(camera) = self.rendered.as_mut() {
                        camera.settled();
                    }
                    MotionStatus::Done {
                        used_s: error.abs() / TURN_RATE_RADPS,
                    }
                } else {
                    let turn = step.copysign(error);
                    self.move_to(x, y, wrap_rad(self.pose.heading_rad + turn), level);
                    MotionStatus::Running
                }
            }
            MotionCommand::RejoinNearest => {
                if let PlanPosition::Node(_) = self.on_graph {
                    return MotionStatus::Done { used_s: 0.0 };
                }
                let nearest = crate::sim::on_plan::nearest_rejoin_node(
                    &self.plan,
                    &self.rejoin_candidates,
                    &self.pose,
                );
                let Some(node) = nearest else {
                    return MotionStatus::Blocked {
                        reason: "no junction on this level to return to".into(),
                    };
                };
                let n = self.plan.nodes[node].clone();
                self.handles.moved_on();
                let status = self.straight_line(n.x_m, n.y_m, None, reach_m);
                if matches!(status, MotionStatus::Done { .. }) {
                    self.on_graph = PlanPosition::Node(node);
                } else {
                    self.on_graph = PlanPosition::OffGraph;
                }
                status
            }
        }
    }

    /// Where one way out of a junction holds several edges along one line (a door on the
    /// corridor's line, the generator's `doors_on_line`, and the junction beyond it), a
    /// laser shows one corridor and the way pairs with one of them: the robot drives the
    /// corridor and stops where its belief expects the next junction (`expect_m`), so the
    /// edge is the one on the line whose length is nearest that. With no expectation the
    /// way's own edge stands.
    fn edge_on_the_line(&self, edge: usize, expect_m: Option<f64>) -> usize {
        let (Some(expect), Some(bearing)) = (expect_m, self.plan.edge_bearing_deg(edge)) else {
            return edge;
        };
        let plan = &self.plan;
        let start = plan.edge_start(edge);
        let level = plan.nodes[plan.edge_end(edge)].level;
        let off = |e: usize| (FloorPlan::travel_m(&plan.edges[e]) - expect).abs();
        plan.outgoing_walkable(start)
            .into_iter()
            .filter(|&e| plan.nodes[plan.edge_end(e)].level == level)
            .filter(|&e| !self.config.blocked_edges.contains(&e))
            .filter(|&e| {
                plan.edge_bearing_deg(e)
                    .is_some_and(|b| bearing_difference_deg(b, bearing) <= ON_THE_LINE_DEG)
            })
            .min_by(|&a, &b| off(a).total_cmp(&off(b)).then(a.cmp(&b)))
            .unwrap_or(edge)
    }

    /// The corridor's straight continuation past `end` when the robot's sensors miss the
    /// junction there (`SensorNoise::junction_miss`), having driven `run_m` since the last
    /// junction it noticed. A junction is always noticed where the core expects one
    /// (`expect_m`: the robot stops where its belief says the next junction is), where a
    /// door is (a place's node), and where no corridor goes straight on (a wall ahead).
    fn unnoticed_continuation(
        &mut self,
        edge: usize,
        end: usize,
        run_m: f64,
        expect_m: Option<f64>,
    ) -> Option<usize> {
        let miss = self.config.sensors.junction_miss;
        if miss <= 0.0
            || expect_m.is_some_and(|m| run_m >= m - EXPECTED_JUNCTION_SLACK_M)
            || self.door_nodes.contains(&end)
        {
            return None;
        }
        let plan = Arc::clone(&self.plan);
        let back = plan.edge_start(edge);
        let heading_deg = self.pose.heading_rad.to_degrees();
        let straight: Vec<usize> = plan
            .outgoing_walkable(end)
            .into_iter()
            .filter(|&e| plan.edge_end(e) != back)
            .filter(|&e| plan.nodes[plan.edge_end(e)].level == plan.nodes[end].level)
            .filter(|&e| !self.config.blocked_edges.contains(&e))
            .filter(|&e| {
                plan.edge_bearing_deg(e)
                    .is_some_and(|b| bearing_difference_deg(b, heading_deg) <= STRAIGHT_ON_DEG)
            })
            .collect();
        let [next] = straight[..] else {
            return None;
        };
        (self.rng.random::<f64>() < miss).then_some(next)
    }

    fn straight_line(
        &mut self,
        x_m: f64,
        y_m: f64,
        final_heading: Option<f64>,
        reach_m: f64,
    ) -> MotionStatus {
        let remaining = self.pose.distance_to(x_m, y_m);
        let heading = if remaining > 1e-6 {
            (y_m - self.pose.y_m).atan2(x_m - self.pose.x_m)
        } else {
            self.pose.heading_rad
        };
        if remaining <= reach_m {
            self.move_to(x_m, y_m, final_heading.unwrap_or(heading), self.pose.level);
            MotionStatus::Done {
                used_s: remaining / self.config.speed_mps,
            }
        } else {
            let t = reach_m / remaining;
            let nx = self.pose.x_m + t * (x_m - self.pose.x_m);
            let ny = self.pose.y_m + t * (y_m - self.pose.y_m);
            self.move_to(nx, ny, heading, self.pose.level);
            MotionStatus::Running
        }
    }
}
