//! A deterministic simulated world built from a floor plan: the robot walks walkable
//! edges (and leaves them for servo detours), a pinhole camera sees signs, and a
//! perception model reads them. Everything random draws from one seeded RNG, in the
//! order the core asks, so a seed fixes the whole run.
//!
//! Long because of its unit tests; the simulated world's sensing is about 600 lines, its
//! driving is `sim::driving`.

pub mod camera_render;
pub mod corridors;
mod driving;
pub mod faults;
#[cfg(feature = "onnx")]
pub mod offline_perception;
pub mod on_plan;
pub mod perception;
pub mod plates;
#[cfg(feature = "onnx")]
pub mod rendered;
#[cfg(not(feature = "onnx"))]
#[path = "rendered_unbuilt.rs"]
pub mod rendered;
pub mod sensors;
pub mod sign_set;

pub use sensors::{OdometryNoise, OpeningSource, SensorNoise, Sensors};

use crate::camera::CameraIntrinsics;
use crate::floorplan::FloorPlan;
use crate::geometry::{
    bearing_difference_deg, point_along, polyline_length, segments_cross, wrap_rad, Map, Odom,
    Pose, Pose2, Transform,
};
use crate::sim::on_plan::{OpeningHandles, PlanPosition};
use crate::world::{
    Location, MotionCommand, MotionStatus, Opening, SignPlane, SignSighting, World, WorldRequest,
    WorldResponse,
};
use perception::{PerceptionModel, ViewGeometry};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct SimConfig {
    pub speed_mps: f64,
    pub intrinsics: CameraIntrinsics,
    pub camera_height_m: f64,
    pub sign_range_m: f64,
    pub max_view_angle_deg: f64,
    /// Odometry drift: fraction of distance (1 sigma) and heading drift per metre;
    /// `None`: exact odometry.
    pub odometry_noise: Option<OdometryNoise>,
    /// How the robot's other sensors miss and err (openings, plates, board tracker).
    pub sensors: SensorNoise,
    /// Where the openings at a junction come from: the noise model over the plan's edges,
    /// or a laser scan ray-cast in the plan's corridors and read by `perception::scan`.
    pub openings_from: OpeningSource,
    /// Which doors carry plates (`sim::plates`); a camera reads them in its view, within
    /// a range their text height sets.
    pub plates: plates::PlateModel,
    /// Depth-based plane estimates: centroid and normal noise (1 sigma).
    pub plane_noise_m: f64,
    pub plane_noise_deg: f64,
    /// Edges (indices) that are physically blocked.
    pub blocked_edges: Vec<usize>,
    /// Where the odometry frame sits in the map at the start; `None`: at the start pose,
    /// as robots' odometry starts at zero. Odometry, sightings and openings are reported
    /// in that frame, so a robot with an unknown start cannot read its map pose off them.
    pub map_from_odom: Option<Transform<Map, Odom>>,
    /// A robot fault and when it strikes (`sim::faults`); `None`: nothing breaks.
    pub fault: Option<faults::RobotFault>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            speed_mps: 1.0,
            intrinsics: CameraIntrinsics::default(),
            camera_height_m: 1.2,
            sign_range_m: 30.0,
            max_view_angle_deg: 75.0,
            odometry_noise: Some(OdometryNoise::DEFAULT),
            sensors: SensorNoise::DEFAULT,
            openings_from: OpeningSource::Model,
            plates: plates::PlateModel::Rooms,
            plane_noise_m: 0.02,
            plane_noise_deg: 1.0,
            blocked_edges: Vec::new(),
            map_from_odom: None,
            fault: None,
        }
    }
}

pub struct SimWorld {
    plan: Arc<FloorPlan>,
    config: SimConfig,
    pose: Pose2,
    odometry: Pose2,
    /// Level of the start: odometry counts levels from it.
    start_level: i64,
    /// Odometer scale error fixed for the run (1 + bias).
    odometry_scale: f64,
    /// Where the robot truly is on the route graph (never shown to the core).
    on_graph: PlanPosition,
    /// The openings shown at the junction (with their edges) and the corridor walked.
    handles: OpeningHandles,
    /// Metres travelled, lift and stairs rides counted at their cost.
    travelled_m: f64,
    /// The board tracker: floor-plan sign id -> tracker id, the signs in the last frame,
    /// and tracker id -> sign id for reads.
    tracks: std::collections::BTreeMap<i64, i64>,
    in_view: std::collections::BTreeSet<i64>,
    track_sign: std::collections::BTreeMap<i64, i64>,
    next_track: i64,
    rng: ChaCha8Rng,
    perception: Box<dyn PerceptionModel>,
    /// Signs bucketed by level and a grid of `sign_range_m` cells, so a camera frame only
    /// looks at the boards around the robot.
    sign_grid: std::collections::BTreeMap<(i64, i64, i64), Vec<usize>>,
    /// The building's door plates (`sim::plates`) and their grid of [`PLATE_CELL_M`] cells.
    door_plates: Vec<crate::floorplan::SignFeature>,
    /// Route nodes that are a place's door: a junction there is always noticed.
    door_nodes: std::collections::BTreeSet<usize>,
    /// Driven since the last junction the robot noticed, along the edges it drove through.
    corridor_run_m: f64,
    /// Junctions the robot's sensors did not notice and drove through.
    junctions_passed: u64,
    /// Lines on each board (by sign id): how large its text is for the trigger.
    sign_lines: std::collections::BTreeMap<i64, usize>,
    plate_grid: std::collections::BTreeMap<(i64, i64, i64), Vec<usize>>,
    /// Route nodes around where the robot left the graph: a detour rejoins among them,
    /// as a robot can only drive back through the space it came from.
    rejoin_candidates: Vec<usize>,
    /// The `rendered` camera, when the real perception chain runs on rendered frames.
    rendered: Option<rendered::RenderedCamera>,
    /// Simulated time driven so far (the rendered camera's frame clock).
    clock_s: f64,
    /// The plan's corridors as a laser sees them (built on the first scan).
    corridors: Option<Arc<corridors::CorridorSpace>>,
    /// What the configured fault did so far.
    fault_log: faults::FaultLog,
    /// Mission time (every tick, driving or not): when faults strike and end.
    world_time_s: f64,
    /// Told at the end of every tick what the robot's drivers would publish (`--mcap`).
    driver_sink: Option<DriverSink>,
}

/// What a simulated robot's drivers publish each tick, for a run's MCAP: its (drifting)
/// odometry and, for scoring and pictures, where it truly is. Never shown to the core.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverTick {
    pub t_s: f64,
    pub odometry: Pose2,
    pub truth: Pose2,
}

/// Receives a [`DriverTick`] at the end of every tick.
pub type DriverSink = Box<dyn FnMut(&DriverTick) + Send>;

/// Grid cell of the plate index: larger than any plate's legible range, so the 3 x 3
/// cells round the robot hold every plate it could read.
const PLATE_CELL_M: f64 = 5.0;
/// A plate hangs on a corridor's wall: the line of sight may end this short of it.
const PLATE_WALL_SLACK_M: f64 = 0.15;

fn grid_cell(x_m: f64, y_m: f64, cell_m: f64) -> (i64, i64) {
    ((x_m / cell_m).floor() as i64, (y_m / cell_m).floor() as i64)
}

impl SimWorld {
    /// A robot standing at `start_node` facing `heading_rad`.
    pub fn new(
        plan: Arc<FloorPlan>,
        config: SimConfig,
        start_node: usize,
        heading_rad: f64,
        seed: u64,
        perception: Box<dyn PerceptionModel>,
    ) -> SimWorld {
        let n = &plan.nodes[start_node];
        let pose = Pose2 {
            x_m: n.x_m,
            y_m: n.y_m,
            heading_rad,
            level: n.level,
        };
        let map_from_odom = config
            .map_from_odom
            .unwrap_or_else(|| Pose::<Map>::of(&pose).as_origin_of());
        let odometry = (map_from_odom.inverse() * Pose::of(&pose)).on_level(0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let odometry_scale = match config.odometry_noise {
            Some(noise) if noise.scale_bias > 0.0 => 1.0 + gaussian(&mut rng) * noise.scale_bias,
            _ => 1.0,
        };
        let cell = config.sign_range_m.max(1.0);
        let mut sign_grid: std::collections::BTreeMap<(i64, i64, i64), Vec<usize>> =
            std::collections::BTreeMap::new();
        for (i, s) in plan.signs.iter().enumerate() {
            let (cx, cy) = grid_cell(s.x_m, s.y_m, cell);
            sign_grid.entry((s.level, cx, cy)).or_default().push(i);
        }
        let door_plates = plates::door_plates(&plan, config.plates);
        let mut plate_grid: std::collections::BTreeMap<(i64, i64, i64), Vec<usize>> =
            std::collections::BTreeMap::new();
        for (i, p) in door_plates.iter().enumerate() {
            let (cx, cy) = grid_cell(p.x_m, p.y_m, PLATE_CELL_M);
            plate_grid.entry((p.level, cx, cy)).or_default().push(i);
        }
        let sign_lines = plan.signs.iter().map(|s| (s.id, s.cues.len())).collect();
        let door_nodes = plan
            .places
            .iter()
            .flat_map(|p| p.access_nodes.iter().copied())
            .collect();
        SimWorld {
            door_nodes,
            corridor_run_m: 0.0,
            junctions_passed: 0,
            sign_lines,
            door_plates,
            plate_grid,
            fault_log: faults::FaultLog::default(),
            world_time_s: 0.0,
            driver_sink: None,
            rendered: None,
            corridors: None,
            clock_s: 0.0,
            rejoin_candidates: Vec::new(),
            sign_grid,
            start_level: pose.level,
            odometry_scale,
            on_graph: PlanPosition::Node(start_node),
            handles: OpeningHandles::default(),
            travelled_m: 0.0,
            tracks: std::collections::BTreeMap::new(),
            in_view: std::collections::BTreeSet::new(),
            track_sign: std::collections::BTreeMap::new(),
            next_track: 1,
            plan,
            config,
            pose,
            odometry,
            rng,
            perception,
        }
    }

    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Called at the end of every tick with the odometry and the true pose (what a
    /// robot's drivers would stream into a bag); draws nothing from the run's RNG, so a
    /// run is the same with it or without.
    pub fn on_driver_tick(&mut self, f: impl FnMut(&DriverTick) + Send + 'static) {
        self.driver_sink = Some(Box::new(f));
    }

    /// Sees through a rendered camera and the real perception chain (see [`rendered`]).
    pub fn with_rendered_camera(mut self, camera: rendered::RenderedCamera) -> SimWorld {
        self.rendered = Some(camera);
        self
    }

    /// Called with every frame the rendered camera renders (RGB, and depth in metres per
    /// pixel); false (and `f` dropped) for a world without one.
    pub fn on_camera_frame(
        &mut self,
        f: impl FnMut(&image::RgbImage, &[f32]) + Send + 'static,
    ) -> bool {
        match self.rendered.as_mut() {
            Some(camera) => {
                camera.on_frame(Box::new(f));
                true
            }
            None => false,
        }
    }

    /// Junctions the robot drove through without its sensors noticing them.
    pub fn junctions_passed(&self) -> u64 {
        self.junctions_passed
    }

    /// What the configured fault did (for tests and benchmarks).
    pub fn fault_log(&self) -> &faults::FaultLog {
        &self.fault_log
    }

    fn fault_active(&self, kind: faults::RobotFaultKind) -> bool {
        self.config
            .fault
            .is_some_and(|f| f.active(kind, self.world_time_s))
    }

    fn fault_due(&self, kind: faults::RobotFaultKind) -> bool {
        self.config
            .fault
            .is_some_and(|f| f.kind == kind && self.world_time_s >= f.at_s)
    }

    /// One-off faults whose time has come: the odometry slip.
    fn apply_due_faults(&mut self) {
        if self.fault_due(faults::RobotFaultKind::OdometrySlip) && !self.fault_log.slipped {
            self.fault_log.slipped = true;
            let h = self.odometry.heading_rad;
            self.odometry.x_m -= h.sin();
            self.odometry.y_m += h.cos();
            self.odometry.heading_rad = wrap_rad(h + 20f64.to_radians());
        }
    }

    /// `blocked-corridor`: the first corridor set off along once the fault is due is
    /// closed for good, both ways (a fire door shut).
    fn close_corridor_if_due(&mut self, edge: usize) -> bool {
        if !self.fault_due(faults::RobotFaultKind::BlockedCorridor)
            || !self.fault_log.closed_edges.is_empty()
            || !matches!(self.on_graph, PlanPosition::Node(_))
            // Fire doors are in corridors, not in lift shafts.
            || self.plan.edge_bearing_deg(edge).is_none()
        {
            return false;
        }
        let reverse = self.plan.reverse_edge(edge);
        // Only a corridor with a way around it: a fire door on the one way through would
        // cut the building in two, a test of nothing but giving up.
        let closed: std::collections::BTreeSet<usize> =
            std::iter::once(edge).chain(reverse).collect();
        let start = self.plan.edge_start(edge);
        let end = self.plan.edge_end(edge);
        if !self.plan.distances_avoiding(&[end], &closed)[start].is_finite() {
            return false;
        }
        for closed in closed {
            self.config.blocked_edges.push(closed);
            self.fault_log.closed_edges.push(closed);
        }
        true
    }

    pub fn rendered_stats(&self) -> Option<rendered::RenderedStats> {
        self.rendered.as_ref().map(|r| r.stats())
    }

    fn camera_pose(&self) -> camera_render::CameraPose {
        camera_render::CameraPose {
            x_m: self.pose.x_m,
            y_m: self.pose.y_m,
            level: self.pose.level,
            heading_rad: self.pose.heading_rad,
            height_m: self.config.camera_height_m,
        }
    }

    /// Viewing geometry of a sign from the current pose, if the camera sees it.
    fn view_of(&self, sign: &crate::floorplan::SignFeature) -> Option<ViewGeometry> {
        self.view_within(
            sign,
            self.config.sign_range_m,
            self.config.max_view_angle_deg,
        )
    }

    /// How the camera sees `sign` from the true pose: within `range_m`, in the field of
    /// view, at most `max_view_angle_deg` off its normal, no drawn wall between.
    fn view_within(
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
    fn tracked_sightings(&mut self) -> Vec<SignSighting> {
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
    fn read_rendered_board(
        &mut self,
        track_id: i64,
    ) -> Result<crate::world::SignReading, perception::ReadError> {
        use perception::ReadError::NoCrop;
        let plan = Arc::clone(&self.plan);
        let camera = self.camera_pose();
        let (k, odometry) = (self.config.intrinsics, self.odometry);
        let Some(rendered) = self.rendered.as_mut() else {
            return Err(NoCrop("no rendered camera".into()));
        };
        let plane = rendered
            .track_plane(track_id)
            .cloned()
            .ok_or_else(|| NoCrop(format!("no board is tracked as {track_id}")))?;
        let crop = rendered
            .crop_of_track(&plan, &k, &camera, &odometry, track_id)
            .map_err(|e| NoCrop(e.to_string()))?;
        let (x, y) = self.map_from_odometry_xy(plane.centroid_m[0], plane.centroid_m[1]);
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
    fn map_from_odometry(&self) -> Transform<Map, Odom> {
        Transform::placing(Pose::of(&self.pose), Pose::of(&self.odometry))
    }

    /// A point of the odometry frame in the map frame, by where the robot truly is.
    fn map_from_odometry_xy(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        self.map_from_odometry().point(x_m, y_m)
    }

    /// Boards in view, identified by their floor-plan sign id (the tracker renames them).
    fn sightings(&mut self) -> Vec<SignSighting> {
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
    fn place_plates(&mut self) -> Vec<String> {
        let legible = self.legible_plates();
        sensors::read_plates(legible, &self.config.sensors, &mut self.rng)
    }

    /// The text of the plates legible from the true pose: in view, in range for their
    /// letters, not too oblique, and not behind a corridor's wall. Sorted, each once.
    fn legible_plates(&mut self) -> Vec<String> {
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

    /// The plan's corridors as walkable space (built on first use).
    fn corridor_space(&mut self) -> Arc<corridors::CorridorSpace> {
        Arc::clone(self.corridors.get_or_insert_with(|| {
            Arc::new(corridors::CorridorSpace::from_plan(
                &self.plan,
                corridors::DEFAULT_CORRIDOR_WIDTH_M,
            ))
        }))
    }

    /// Where the robot is, as it knows it.
    fn location(&self) -> Location {
        self.handles.location(&self.on_graph)
    }

    /// Corridors the robot sees leaving its junction, bearings in the odometry frame;
    /// drawn once per arrival (the same answer until it moves on).
    fn openings(&mut self) -> Vec<Opening> {
        let PlanPosition::Node(node) = self.on_graph else {
            return Vec::new();
        };
        if let Some(shown) = self.handles.shown_at(node) {
            return shown;
        }
        let rot_deg = (self.odometry.heading_rad - self.pose.heading_rad).to_degrees();
        let truth = crate::sim::on_plan::openings(&self.plan, node, rot_deg);
        let seen = match self.config.openings_from {
            OpeningSource::Model => {
                sensors::seen_openings(&truth, &self.config.sensors, &mut self.rng)
            }
            OpeningSource::LaserScan => {
                let ranges = self.laser_scan();
                sensors::openings_from_scan(&truth, &ranges, self.odometry.heading_rad.to_degrees())
            }
        };
        self.handles.show(node, seen)
    }

    /// A laser scan from where the robot truly stands (see [`sensors::laser_scan`]).
    fn laser_scan(&mut self) -> Vec<f32> {
        let space = self.corridor_space();
        sensors::laser_scan(&space, &self.pose, &mut self.rng)
    }
}

impl World for SimWorld {
    fn end_tick(&mut self, dt_s: f64) {
        self.world_time_s += dt_s.max(0.0);
        if let Some(sink) = self.driver_sink.as_mut() {
            sink(&DriverTick {
                t_s: self.world_time_s,
                odometry: self.odometry,
                truth: self.pose,
            });
        }
    }

    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        use faults::RobotFaultKind as Fault;
        self.apply_due_faults();
        let refuse = match request {
            WorldRequest::Sightings | WorldRequest::ReadSign { .. }
                if self.fault_active(Fault::CameraOutage) =>
            {
                Some("the camera has published no frame for a while")
            }
            WorldRequest::ReadSign { .. } if self.fault_active(Fault::ParserOutage) => {
                Some("the sign reader's endpoint does not answer")
            }
            _ => None,
        };
        if let Some(reason) = refuse {
            self.fault_log.refused_requests += 1;
            return WorldResponse::Unavailable {
                reason: reason.into(),
            };
        }
        if let WorldRequest::Drive { .. } = request {
            if self.fault_active(Fault::Stall) {
                // The drive takes the command and does nothing: time passes, no motion.
                self.fault_log.stalled_steps += 1;
                return WorldResponse::Motion {
                    status: MotionStatus::Running,
                };
            }
            if self.fault_active(Fault::MotionAbort) {
                self.fault_log.aborted_motions += 1;
                return WorldResponse::Motion {
                    status: MotionStatus::Aborted {
                        reason: "the drive aborted the motion (controller fault)".into(),
                    },
                };
            }
        }
        match request {
            WorldRequest::Localize => WorldResponse::Localized {
                odometry: self.odometry,
                location: self.location(),
                openings: self.openings(),
            },
            WorldRequest::Sightings => WorldResponse::Sightings {
                signs: self.tracked_sightings(),
            },
            WorldRequest::PlacePlates => WorldResponse::PlacePlates {
                names: self.place_plates(),
            },
            WorldRequest::Drive { command, dt_s } => {
                self.clock_s += dt_s.max(0.0);
                WorldResponse::Motion {
                    status: self.drive(command, *dt_s),
                }
            }
            WorldRequest::Stop => WorldResponse::Stopped,
            WorldRequest::ReadSign { track_id } if self.rendered.is_some() => {
                perception::reading_response(self.read_rendered_board(*track_id))
            }
            WorldRequest::ReadSign { track_id } => {
                use perception::ReadError::NoCrop;
                let plan = Arc::clone(&self.plan);
                let sign_id = self.track_sign.get(track_id).copied();
                let result = match sign_id.and_then(|id| plan.signs.iter().find(|s| s.id == id)) {
                    None => Err(NoCrop(format!("no board is tracked as {track_id}"))),
                    Some(sign) => match self.view_of(sign) {
                        None => Err(NoCrop(format!("sign {track_id} is not in view"))),
                        Some(view) => self.perception.read(sign, view, &mut self.rng),
                    },
                };
                // The reader names the board the robot asked about, by its tracker id.
                perception::reading_response(result.map(|mut r| {
                    r.track_id = *track_id;
                    r
                }))
            }
            WorldRequest::GroundTruth => WorldResponse::GroundTruth {
                pose: Some(self.pose),
                travelled_m: Some(self.travelled_m),
            },
        }
    }
}

/// One standard normal draw.
pub(crate) fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample::<f64, _>(rand_distr::StandardNormal)
}

#[cfg(test)]
mod tests {
    use super::perception::OraclePerception;
    use super::*;
    use crate::floorplan::parse_floor_plan;

    /// A corridor along x with a board at its end facing back down it, and a wall stub.
    fn corridor(wall: bool) -> Arc<FloorPlan> {
        let wall_feature = if wall {
            r#",{"type":"Feature","properties":{"id":90,"metadata":{"kind":"wall"}},"geometry":{"type":"LineString","coordinates":[[20,-3],[20,3]]}}"#
        } else {
            ""
        };
        let text = format!(
            r#"{{"type":"FeatureCollection","features":[
            {{"type":"Feature","properties":{{"id":1}},"geometry":{{"type":"Point","coordinates":[0,0]}}}},
            {{"type":"Feature","properties":{{"id":2,"metadata":{{"name":"End"}}}},"geometry":{{"type":"Point","coordinates":[40,0]}}}},
            {{"type":"Feature","properties":{{"id":10,"startid":1,"endid":2}},"geometry":{{"type":"LineString","coordinates":[[0,0],[40,0]]}}}},
            {{"type":"Feature","properties":{{"id":11,"startid":2,"endid":1}},"geometry":{{"type":"LineString","coordinates":[[40,0],[0,0]]}}}},
            {{"type":"Feature","properties":{{"id":20,"metadata":{{"kind":"sign","facing_deg":180,"cues":[{{"place":"End","label":"text","dir":"locational"}}]}}}},"geometry":{{"type":"Point","coordinates":[41,0]}}}}
            {wall_feature}]}}"#
        );
        Arc::new(parse_floor_plan(&text, "corridor").unwrap())
    }

    fn world_at(plan: &Arc<FloorPlan>, x: f64, heading_deg: f64) -> SimWorld {
        let mut w = SimWorld::new(
            Arc::clone(plan),
            SimConfig {
                sensors: SensorNoise::IDEAL,
                odometry_noise: None,
                ..SimConfig::default()
            },
            0,
            heading_deg.to_radians(),
            1,
            Box::new(OraclePerception),
        );
        w.pose.x_m = x;
        w
    }

    #[test]
    fn boards_are_seen_in_range_in_view_and_not_through_walls() {
        let plan = corridor(false);
        assert_eq!(
            world_at(&plan, 15.0, 0.0).sightings().len(),
            1,
            "26 m ahead: seen"
        );
        assert!(
            world_at(&plan, 5.0, 0.0).sightings().is_empty(),
            "36 m ahead: out of range"
        );
        assert!(
            world_at(&plan, 15.0, 180.0).sightings().is_empty(),
            "behind the camera"
        );
        assert!(
            world_at(&plan, 15.0, 50.0).sightings().is_empty(),
            "outside the 90 degree field of view"
        );
        assert_eq!(
            world_at(&plan, 15.0, 40.0).sightings().len(),
            1,
            "inside the field of view"
        );
        assert!(
            world_at(&plan, 40.5, 0.0).sightings().is_empty(),
            "too close: above the vertical field of view"
        );
        let walled = corridor(true);
        assert!(
            world_at(&walled, 15.0, 0.0).sightings().is_empty(),
            "behind a wall"
        );
        assert_eq!(
            world_at(&walled, 25.0, 0.0).sightings().len(),
            1,
            "past the wall"
        );
    }

    #[test]
    fn boards_seen_from_behind_or_edge_on_are_not_seen() {
        let plan = corridor(false);
        // From beyond the board, looking back at its blank side.
        let mut w = world_at(&plan, 50.0, 180.0);
        w.pose.x_m = 55.0;
        assert!(w.sightings().is_empty());
        // 80 degrees off the board's normal.
        let mut w = world_at(&plan, 0.0, 0.0);
        w.pose.x_m = 41.0 - 3.0 * 80f64.to_radians().cos();
        w.pose.y_m = 3.0 * 80f64.to_radians().sin();
        w.pose.heading_rad = (-w.pose.y_m).atan2(41.0 - w.pose.x_m);
        assert!(w.sightings().is_empty());
    }

    #[test]
    fn motion_follows_edges_at_speed_and_only_from_their_start() {
        let plan = corridor(false);
        let mut w = world_at(&plan, 0.0, 0.0);
        let opening = w.openings()[0].handle;
        let mut t = 0.0;
        loop {
            match w.drive(
                &MotionCommand::TakeOpening {
                    opening,
                    expect_m: None,
                },
                0.1,
            ) {
                MotionStatus::Running => t += 0.1,
                MotionStatus::Done { used_s } => {
                    t += used_s;
                    break;
                }
                MotionStatus::Blocked { reason } | MotionStatus::Aborted { reason } => {
                    panic!("{reason}")
                }
            }
        }
        assert!((t - 40.0).abs() < 1e-6, "40 m at 1 m/s took {t} s");
        assert_eq!(w.on_graph, PlanPosition::Node(1));
        assert_eq!(w.location(), Location::Junction);
        // The handle was for the junction left behind: no longer valid.
        assert!(matches!(
            w.drive(
                &MotionCommand::TakeOpening {
                    opening,
                    expect_m: None
                },
                0.1
            ),
            MotionStatus::Blocked { .. }
        ));
    }

    #[test]
    fn noisy_odometry_drifts_and_exact_does_not() {
        let plan = corridor(false);
        for noisy in [false, true] {
            let config = SimConfig {
                odometry_noise: noisy.then_some(OdometryNoise {
                    distance_fraction: 0.05,
                    heading_deg_per_m: 1.0,
                    scale_bias: 0.02,
                }),
                sensors: SensorNoise::IDEAL,
                ..SimConfig::default()
            };
            let mut w = SimWorld::new(
                Arc::clone(&plan),
                config,
                0,
                0.0,
                3,
                Box::new(OraclePerception),
            );
            let opening = w.openings()[0].handle;
            while matches!(
                w.drive(
                    &MotionCommand::TakeOpening {
                        opening,
                        expect_m: None
                    },
                    0.5
                ),
                MotionStatus::Running
            ) {}
            let error = w.odometry.distance_to(w.pose.x_m, w.pose.y_m);
            if noisy {
                assert!(error > 0.01, "noisy odometry did not drift");
            } else {
                assert!(error < 1e-9, "exact odometry drifted by {error}");
            }
        }
    }
}
