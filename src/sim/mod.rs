//! A deterministic simulated world built from a floor plan: the robot walks walkable
//! edges (and leaves them for servo detours), a pinhole camera sees signs, and a
//! perception model reads them. Everything random draws from one seeded RNG, in the
//! order the core asks, so a seed fixes the whole run.
//!
//! What the camera sees from the true pose (boards in view, sightings, door plates) is
//! `sim::sight`; its driving is `sim::driving`.

pub mod camera_render;
pub mod corridors;
mod driving;
pub mod faults;
pub mod noisy_perception;
#[cfg(feature = "onnx")]
pub mod offline_perception;
pub mod on_plan;
pub mod perception;
pub mod perception_models;
pub mod plates;
#[cfg(feature = "onnx")]
pub mod rendered;
#[cfg(not(feature = "onnx"))]
#[path = "rendered_unbuilt.rs"]
pub mod rendered;
pub mod sensors;
mod sight;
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
    pub fn with_rendered_camera(mut self, mut camera: rendered::RenderedCamera) -> SimWorld {
        camera.set_door_plates(self.door_plates.clone());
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
mod tests;
