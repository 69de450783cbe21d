//! What the simulated robot's camera sees from its true pose: the boards in view (in
//! range, in the field of view, not edge-on, no wall between), the sightings the tracker
//! reports of them in the odometry frame, the board the rendered camera reads, and the
//! door plates legible from where the robot stands.

use super::*;

impl SimWorld {
    pub(super) fn camera_pose(&self) -> camera_render::CameraPose {
        camera_render::CameraPose {
            x_m: self.pose.x_m,
            y_m: self.pose.y_m,
            level: self.pose.level,
            heading_rad: self.pose.heading_rad,
            height_m: self.config.camera_height_m,
        }
    }

    /// Viewing geometry of a sign from the current pose, if the camera sees it.
    pub(super) fn view_of(&self, sign: &crate::floorplan::SignFeature) -> Option<ViewGeometry> {
        self.view_within(
            sign,
            self.config.sign_range_m,
            self.config.max_view_angle_deg,
        )
    }

    /// How the camera sees `sign` from the true pose: within `range_m`, in the field of
    /// view, at most `max_view_angle_deg` off its normal, no drawn wall between.
    pub(super) fn view_within(
        &self,
        sign: &crate::floorplan::SignFeature,
        range_m: f64,
        max_view_angle_deg: f64,
    ) -> Option<ViewGeometry> {
        if sign.level != self.pose.level {
            return None;
        }
        let (dx, dy) = (sign.x_m - self.pose.x_m, sign.y_m - self.pose.y_m);
        let distance_m = dx.hypot(dy);
        if distance_m > range_m || distance_m < 0.05 {
            return None;
        }
        let bearing = dy.atan2(dx).to_degrees();
        let k = &self.config.intrinsics;
        if bearing_difference_deg(bearing, self.pose.heading_rad.to_degrees()) > k.hfov_deg() / 2.0
        {
            return None;
        }
        let rise = sign.height_m - self.config.camera_height_m;
        if rise.abs().atan2(distance_m).to_degrees() > k.vfov_deg() / 2.0 {
            return None;
        }
        let view_angle_deg = bearing_difference_deg(sign.facing_deg, bearing + 180.0);
        if view_angle_deg > max_view_angle_deg {
            return None;
        }
        let from = [self.pose.x_m, self.pose.y_m];
        let to = [sign.x_m, sign.y_m];
        let blocked = self
            .plan
            .walls
            .iter()
            .filter(|w| w.level == sign.level)
            .any(|w| {
                w.points
                    .windows(2)
                    .any(|s| segments_cross(from, to, s[0], s[1]))
            });
        if blocked {
            return None;
        }
        Some(ViewGeometry {
            distance_m,
            view_angle_deg,
        })
    }

    /// Boards in view with tracker ids: a board keeps its id while it stays in view; one
    /// that comes back into view may get a new one (`track_switch`).
    pub(super) fn tracked_sightings(&mut self) -> Vec<SignSighting> {
        if self.rendered.is_some() {
            // The rendered camera tracks the boards it detects itself.
            return self.sightings();
        }
        let mut signs = self.sightings();
        let mut now = std::collections::BTreeSet::new();
        let mut missed = std::collections::BTreeSet::new();
        for s in &mut signs {
            let sign_id = s.track_id;
            now.insert(sign_id);
            // The trigger may miss a board on this frame (more often a small one); the
            // tracker keeps its id, as it keeps a board it sees on most frames.
            let lines = self.sign_lines.get(&sign_id).copied().unwrap_or(1).max(1);
            let line_px = self.config.intrinsics.fy_px * s.plane.height_m / lines as f64 * 0.6
                / s.distance_m.max(0.1)
                * s.view_angle_deg.to_radians().cos().max(0.0).sqrt();
            let miss = sensors::trigger_miss_chance(&self.config.sensors, line_px);
            if miss > 0.0 && self.rng.random::<f64>() < miss {
                missed.insert(sign_id);
            }
            let reacquired = !self.in_view.contains(&sign_id);
            let switch = reacquired
                && self.tracks.contains_key(&sign_id)
                && self.config.sensors.track_switch > 0.0
                && self.rng.random::<f64>() < self.config.sensors.track_switch;
            let track = match self.tracks.get(&sign_id) {
                Some(&t) if !switch => t,
                _ => {
                    let t = self.next_track;
                    self.next_track += 1;
                    self.tracks.insert(sign_id, t);
                    self.track_sign.insert(t, sign_id);
                    t
                }
            };
            s.track_id = track;
        }
        self.in_view = now;
        signs.retain(|s| {
            self.track_sign
                .get(&s.track_id)
                .is_none_or(|sign_id| !missed.contains(sign_id))
        });
        signs
    }

    /// Reads the tracked board `track_id` through the rendered camera: its crop from where
    /// the robot stands goes to the parser. Which floor-plan sign the board is (the sign
    /// nearest its plane) is asked only here, because the simulated parsers read a sign's
    /// cues; a board that is none goes to the parser as pixels only.
    pub(super) fn read_rendered_board(
        &mut self,
        track_id: i64,
    ) -> Result<crate::world::SignReading, perception::ReadError> {
        use perception::ReadError::NoCrop;
        let plan = Arc::clone(&self.plan);
        let camera = self.camera_pose();
        let (k, odometry, clock_s) = (self.config.intrinsics, self.odometry, self.clock_s);
        let Some(rendered) = self.rendered.as_mut() else {
            return Err(NoCrop("no rendered camera".into()));
        };
        let centroid_m = rendered
            .track_centroid(track_id)
            .ok_or_else(|| NoCrop(format!("no board is tracked as {track_id}")))?;
        let crop = rendered
            .crop_of_track(&plan, &k, &camera, &odometry, track_id, clock_s)
            .map_err(|e| NoCrop(e.to_string()))?;
        let (x, y) = self.map_from_odometry_xy(centroid_m[0], centroid_m[1]);
        let sign = plan
            .signs
            .iter()
            .filter(|s| s.level == self.pose.level)
            .map(|s| ((s.x_m - x).hypot(s.y_m - y), s))
            .filter(|(d, _)| *d <= 1.5)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, s)| s);
        let matched = sign.and_then(|s| self.view_of(s).map(|v| (s, v)));
        if let Some(rendered) = self.rendered.as_mut() {
            rendered.count_read(matched.is_some());
        }
        let result = match matched {
            Some((sign, view)) => self.perception.read_crop(sign, view, &crop, &mut self.rng),
            None => self.perception.read_unmapped_crop(track_id, &crop),
        };
        result.map(|mut r| {
            r.track_id = track_id;
            r
        })
    }

    /// Where the (drifting) odometry frame sits in the map now, by where the robot truly
    /// is and where its odometry says it is.
    pub(super) fn map_from_odometry(&self) -> Transform<Map, Odom> {
        Transform::placing(Pose::of(&self.pose), Pose::of(&self.odometry))
    }

    /// A point of the odometry frame in the map frame, by where the robot truly is.
    pub(super) fn map_from_odometry_xy(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        self.map_from_odometry().point(x_m, y_m)
    }

    /// Boards in view, identified by their floor-plan sign id (the tracker renames them).
    pub(super) fn sightings(&mut self) -> Vec<SignSighting> {
        let plan = Arc::clone(&self.plan);
        if self.rendered.is_some() {
            let camera = self.camera_pose();
            let (k, odometry, clock_s) = (self.config.intrinsics, self.odometry, self.clock_s);
            if let Some(rendered) = self.rendered.as_mut() {
                return rendered.sightings(&plan, &k, &camera, &odometry, clock_s);
            }
        }
        let mut out = Vec::new();
        let (cx, cy) = grid_cell(
            self.pose.x_m,
            self.pose.y_m,
            self.config.sign_range_m.max(1.0),
        );
        let mut nearby: Vec<usize> = Vec::new();
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(v) = self.sign_grid.get(&(self.pose.level, cx + dx, cy + dy)) {
                    nearby.extend(v);
                }
            }
        }
        nearby.sort_unstable();
        for sign in nearby.into_iter().map(|i| &plan.signs[i]) {
            let Some(view) = self.view_of(sign) else {
                continue;
            };
            let normal_error = gaussian(&mut self.rng) * self.config.plane_noise_deg.to_radians();
            let map_c = [
                sign.x_m + gaussian(&mut self.rng) * self.config.plane_noise_m,
                sign.y_m + gaussian(&mut self.rng) * self.config.plane_noise_m,
            ];
            // The plane is measured from the robot: relative to the true pose, placed at the
            // same offset from the odometry pose.
            let odom_from_map = self.map_from_odometry().inverse();
            let (cx, cy) = odom_from_map.point(map_c[0], map_c[1]);
            let c = [
                cx,
                cy,
                sign.height_m + gaussian(&mut self.rng) * self.config.plane_noise_m,
            ];
            // Facing in the odometry frame: the map facing turned as odometry is turned.
            let facing = sign.facing_deg.to_radians() + normal_error + odom_from_map.yaw_rad();
            // Size, distance and view angle as the depth fit measures them.
            let noise = self.config.sensors;
            let size_error = 1.0 + gaussian(&mut self.rng) * noise.board_size_fraction;
            let distance_error = 1.0 + gaussian(&mut self.rng) * noise.distance_fraction;
            let angle_error_deg = gaussian(&mut self.rng) * noise.view_angle_deg;
            out.push(SignSighting {
                track_id: sign.id,
                distance_m: view.distance_m * distance_error.max(0.5),
                view_angle_deg: (view.view_angle_deg + angle_error_deg).clamp(0.0, 89.0),
                plane: SignPlane {
                    centroid_m: c,
                    normal: [facing.cos(), facing.sin(), 0.0],
                    width_m: sign.size_m[0] * size_error.max(0.5),
                    height_m: sign.size_m[1] * size_error.max(0.5),
                },
            });
        }
        out
    }

    /// Door plates as read: those the camera sees legibly now (`sim::plates`), each of
    /// which may be missed or misread on this look.
    /// With the rendered camera, the plates its frames showed within reach of where the
    /// odometry says the robot stands (read by OCR, as on a robot).
    pub(super) fn place_plates(&mut self) -> Vec<String> {
        if self.rendered.is_some() {
            // The newest frame first (rendered at the camera's rate).
            let _ = self.sightings();
            let here_m = [self.odometry.x_m, self.odometry.y_m];
            let clock_s = self.clock_s;
            if let Some(rendered) = self.rendered.as_mut() {
                return rendered.plates_near(here_m, plates::PLATE_REACH_M, clock_s);
            }
        }
        let legible = self.legible_plates();
        sensors::read_plates(legible, &self.config.sensors, &mut self.rng)
    }

    /// The text of the plates legible from the true pose: in view, in range for their
    /// letters, not too oblique, and not behind a corridor's wall. Sorted, each once.
    pub(super) fn legible_plates(&mut self) -> Vec<String> {
        let range_m =
            plates::legible_range_m(plates::PLATE_TEXT_HEIGHT_M, self.config.intrinsics.fx_px);
        let (cx, cy) = grid_cell(self.pose.x_m, self.pose.y_m, PLATE_CELL_M);
        let mut seen: Vec<usize> = Vec::new();
        for gx in cx - 1..=cx + 1 {
            for gy in cy - 1..=cy + 1 {
                let Some(cell) = self.plate_grid.get(&(self.pose.level, gx, gy)) else {
                    continue;
                };
                seen.extend(cell.iter().copied().filter(|&i| {
                    self.view_within(
                        &self.door_plates[i],
                        range_m,
                        plates::MAX_PLATE_INCIDENCE_DEG,
                    )
                    .is_some()
                }));
            }
        }
        let from = [self.pose.x_m, self.pose.y_m];
        let level = self.pose.level;
        let mut names: Vec<String> = Vec::new();
        for i in seen {
            let to = [self.door_plates[i].x_m, self.door_plates[i].y_m];
            if self
                .corridor_space()
                .clear_line(level, from, to, PLATE_WALL_SLACK_M)
            {
                names.push(self.door_plates[i].cues[0].place.clone());
            }
        }
        names.sort();
        names.dedup();
        names
    }
}
