//! What the mission does where the robot stands at a junction: the world's localization
//! (odometry, where it is, the openings it sees), the belief's update with the motion
//! since the last junction and the openings here, and the guidance a board gave anchored
//! to the junction it was read at.

use super::*;

impl<W: World> Mission<W> {
    /// At most this many openings are taken from one localization (a junction has a
    /// handful; a world answering thousands is broken).
    const MAX_OPENINGS: usize = 64;

    pub(super) fn localize(&mut self) {
        if let WorldResponse::Localized {
            odometry,
            location,
            mut openings,
        } = self.call(WorldRequest::Localize)
        {
            let finite = odometry.x_m.is_finite()
                && odometry.y_m.is_finite()
                && odometry.heading_rad.is_finite();
            if !finite {
                self.failure = Some(format!(
                    "the world reported a non-finite odometry pose: {odometry:?}"
                ));
                return;
            }
            // A replayed or remote world may answer nonsense: keep only usable openings.
            openings.retain(|o| o.bearing_deg.is_none_or(f64::is_finite));
            openings.truncate(Self::MAX_OPENINGS);
            self.openings = openings;
            self.odometry = Some(odometry);
            self.junctions.odometry(&odometry);
            self.location = location;
        }
    }

    /// The robot stands at a junction: a keyframe, the junction recognised or added in
    /// its own memory, and belief updates from the motion since the last junction, the
    /// corridors seen here, and a sign read on the way. `came_by`: the (junction, way) of
    /// the corridor it walked here, if it did.
    pub(super) fn arrive_at_junction(&mut self, moved: bool, came_by: Option<(usize, usize)>) {
        self.localize();
        self.arrival
            .at_junction(self.odometry.map(|p| p.heading_rad));
        let Some(odometry) = self.odometry else {
            return;
        };
        if self.location != Location::Junction {
            return;
        }
        self.topomap.add_keyframe(round3(self.t_s), odometry);
        // Off a lift or stairs with no floor plan: the landing's directory says whether
        // the goal is on this level, and it may be behind the robot.
        if self.config.strategy == Strategy::Mapless
            && self
                .last_node_odometry
                .is_some_and(|last| last.level != odometry.level)
        {
            self.arrival.look_for_boards();
        }
        if self.config.strategy == Strategy::Signs || self.config.strategy == Strategy::Oracle {
            self.update_belief(moved, odometry);
        }
        self.last_node_odometry = Some(odometry);
        let plan_node = self.localized_node();
        let arrival = self
            .junctions
            .arrive(&odometry, &self.openings, came_by, plan_node);
        self.junction = Some(arrival.junction);
        self.opening_ways = arrival.ways;
        self.after_belief_update();
    }

    /// Belief updates at a junction: motion since the last one, openings, a pending sign,
    /// door plates (signs only).
    pub(super) fn update_belief(&mut self, moved: bool, odometry: Pose2) {
        // The plates are asked of the world before the clock starts: a camera that reads
        // them from a frame (the rendered camera, a robot's) takes its OCR's time, which
        // is the world's, not the belief's.
        let plates = match self.config.strategy {
            Strategy::Signs => match self.call(WorldRequest::PlacePlates) {
                WorldResponse::PlacePlates { names } => Some(names),
                _ => None,
            },
            _ => None,
        };
        let started = std::time::Instant::now();
        self.update_belief_untimed(moved, odometry, plates);
        self.belief_cost.updates += 1;
        self.belief_cost.total_s += started.elapsed().as_secs_f64();
    }

    /// The belief's updates at a junction, `plates` the door plates read there (asked
    /// only by `signs`).
    pub(super) fn update_belief_untimed(
        &mut self,
        moved: bool,
        odometry: Pose2,
        plates: Option<Vec<String>>,
    ) {
        let plan = Arc::clone(&self.plan);
        let belief = match self.config.strategy {
            // Told the start: all mass on it, then tracked by the same updates.
            Strategy::Oracle => self.belief.get_or_insert_with(|| {
                Belief::known(
                    Arc::clone(&plan),
                    self.config.start_node,
                    self.config.start_yaw_deg,
                )
            }),
            _ => self
                .belief
                .get_or_insert_with(|| Belief::uniform(Arc::clone(&plan))),
        };
        // Which update first puts the top hypothesis over the threshold at this junction:
        // the report says what localized the robot (junctions, a board, a plate).
        let above = |b: &Belief| b.top().probability >= LOCALIZED_THRESHOLD;
        let mut was_above = above(belief);
        let mut by: Option<&'static str> = None;
        let mut step = |b: &Belief, cue: &'static str, by: &mut Option<&'static str>| {
            let now = above(b);
            if now && !was_above {
                *by = Some(cue);
            } else if !now {
                *by = None;
            }
            was_above = now;
        };
        if moved {
            if let Some(last) = self.last_node_odometry {
                belief.motion_update(
                    [odometry.x_m - last.x_m, odometry.y_m - last.y_m],
                    odometry.level - last.level,
                );
            }
        }
        let seen: Vec<SeenOpening> = self
            .openings
            .iter()
            .map(|o| SeenOpening {
                bearing_deg: o.bearing_deg,
                level_change: o.level_change,
            })
            .collect();
        belief.openings_update(&seen);
        step(belief, "junctions", &mut by);
        let suspects = attention::weigh_signs(belief, std::mem::take(&mut self.pending_signs));
        step(belief, "boards", &mut by);
        if let Some(names) = plates {
            belief.plate_update(&names);
            step(belief, "plates", &mut by);
        }
        for (track_id, why) in suspects {
            self.suspect_signs.push(track_id);
            self.event(EventKind::SuspectSign, why);
        }
        if by.is_some() {
            self.localizing_cue = by;
        }
    }

    /// The cue read last applies at the junction the robot returns to; remember it there
    /// (a cue naming the goal is not replaced by one naming a nearby place).
    pub(super) fn anchor_guidance(&mut self, junction: usize) {
        let Some(g) = self
            .guidance
            .as_mut()
            .filter(|g| g.anchor_junction.is_none())
        else {
            return;
        };
        g.anchor_junction = Some(junction);
        // Another board of this junction named the same target: both arrows count.
        if let Some((_, old)) = self
            .remembered_cues
            .get(&junction)
            .filter(|(_, old)| old.target == g.target && old.track_id != g.track_id)
        {
            g.other_boards_deg = old.boards_deg();
        }
        let g = g.clone();
        let keep_old = self
            .remembered_cues
            .get(&junction)
            .is_some_and(|(old_names_goal, _)| *old_names_goal && !g.names_goal);
        if !keep_old {
            self.remembered_cues.insert(junction, (g.names_goal, g));
        }
    }

    /// Heading the robot travels, degrees, odometry frame.
    pub(super) fn travel_heading_deg(&self) -> Option<f64> {
        self.odometry.map(|p| p.heading_rad.to_degrees())
    }

    /// The floor-plan node the belief is confident the robot is at.
    pub(super) fn localized_node(&self) -> Option<usize> {
        self.localized().map(|h| h.node)
    }

    pub(super) fn localized(&self) -> Option<Hypothesis> {
        self.belief
            .as_ref()
            .map(Belief::top)
            .filter(|h| h.probability >= LOCALIZED_THRESHOLD)
    }
}
