//! A mission: the tree's actions acting on a [`World`], the sign-following navigation
//! they use, and the report. The mission sees the world only through `WorldRequest`s,
//! which is why the same mission runs in simulation, in replay and on a robot.

pub mod report;

use crate::bt::{Action, ActionExecutor, Behavior, Status, TickLogEntry, TreeRunner};
use crate::camera::CameraIntrinsics;
use crate::cue::{place_name_similarity, Cue, PLACE_MATCH_THRESHOLD};
use crate::floorplan::FloorPlan;
use crate::geometry::{bearing_difference_deg, polyline_length, wrap_deg, Pose2};
use crate::servo::{canonical_viewpoint, ServoOptions, Viewpoint};
use crate::topomap::belief::{Belief, Hypothesis, SeenOpening, LOCALIZED_THRESHOLD};
use crate::topomap::TopoMap;
use crate::world::{
    GraphLocation, MotionCommand, MotionStatus, SignPlane, SignReading, SignSighting, World,
    WorldRequest, WorldResponse,
};
use report::{round3, spl, MissionEvent, MissionReport};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// How the robot decides where to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Read signs and follow the cues that name the goal; explore where none does.
    Signs,
    /// Read signs but use no floor plan: follow cues naming the goal, else explore.
    Mapless,
    /// Never read signs: explore the least-visited ways (the baseline).
    Explore,
    /// Know the start and the floor plan: walk the shortest path (the upper bound).
    Oracle,
}

impl Strategy {
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Signs => "signs",
            Strategy::Mapless => "mapless",
            Strategy::Explore => "explore",
            Strategy::Oracle => "oracle",
        }
    }
}

#[derive(Clone, Debug)]
pub struct MissionConfig {
    pub goal: String,
    pub start_node: usize,
    pub seed: u64,
    pub strategy: Strategy,
    pub perception: String,
    pub max_time_s: f64,
    pub dt_s: f64,
    pub success_radius_m: f64,
    pub intrinsics: CameraIntrinsics,
    pub servo: ServoOptions,
    /// Reads of one sign that may fail before it is ignored.
    pub max_parse_attempts: u32,
    /// An edge walked this many times means the robot is going round in circles.
    pub max_edge_visits: u32,
    /// The trigger fires on boards at most this far away.
    pub trigger_range_m: f64,
    pub record: bool,
    pub tick_log: bool,
}

impl MissionConfig {
    pub fn new(goal: &str, start_node: usize) -> MissionConfig {
        MissionConfig {
            goal: goal.to_string(),
            start_node,
            seed: 0,
            strategy: Strategy::Signs,
            perception: "noisy".into(),
            max_time_s: 900.0,
            dt_s: 0.1,
            success_radius_m: 1.0,
            intrinsics: CameraIntrinsics::default(),
            servo: ServoOptions::default(),
            max_parse_attempts: 2,
            max_edge_visits: 4,
            trigger_range_m: 12.0,
            record: false,
            tick_log: false,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("unknown goal {goal:?}: no place of floor plan {map:?} matches it{}", if suggestions.is_empty() { String::new() } else { format!(" (closest: {})", suggestions.join(", ")) })]
    UnknownGoal {
        goal: String,
        map: String,
        suggestions: Vec<String>,
    },
    #[error("goal {goal:?} has no walkable route node in the floor plan")]
    UnreachableGoal { goal: String },
    #[error("start node index {0} is not a route node")]
    BadStart(usize),
}

/// One line of a recording: a request the core made and what the world answered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordedCall {
    pub tick: u64,
    pub request: WorldRequest,
    pub response: WorldResponse,
}

/// A sign the robot read: what went into the map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SignObservation {
    pub t_s: f64,
    pub sign_id: i64,
    /// Odometry frame.
    pub pose: Pose2,
    /// Map frame, where the world knows it (simulation): for pictures and scoring.
    pub true_pose: Option<Pose2>,
    pub plane: SignPlane,
    pub reading: SignReading,
}

/// Where a cue naming the goal says to go.
#[derive(Clone, Debug, PartialEq)]
struct Guidance {
    /// The junction the cue applies at: set when the robot is back on the graph there.
    anchor_node: Option<usize>,
    names_goal: bool,
    bearings_deg: Vec<f64>,
    sign_id: i64,
    cue: Cue,
}

/// Receives every mission event as it happens.
pub type ProgressSink = Box<dyn FnMut(&MissionEvent) + Send>;

/// Receives every belief sample (the floor-plan hypothesis at the top) as it is taken.
pub type BeliefSink = Box<dyn FnMut(&report::BeliefSample) + Send>;

pub struct Mission<W: World> {
    plan: Arc<FloorPlan>,
    world: W,
    config: MissionConfig,
    goal_place: usize,
    goal_distances: Vec<f64>,
    tick: u64,
    t_s: f64,
    // perception
    sightings_cache: Option<(u64, Vec<SignSighting>)>,
    seen: BTreeSet<i64>,
    read: BTreeSet<i64>,
    attempts: BTreeMap<i64, u32>,
    target: Option<SignSighting>,
    viewpoint: Option<Viewpoint>,
    last_reading: Option<(SignSighting, SignReading)>,
    pub observations: Vec<SignObservation>,
    // navigation
    location: GraphLocation,
    odometry: Option<Pose2>,
    planned: Option<MotionCommand>,
    /// The motion action whose command the world is executing, and that command.
    active_motion: Option<(Action, MotionCommand)>,
    guidance: Option<Guidance>,
    /// The best cue read for each junction, remembered: a world bearing stays true
    /// whichever way the robot comes back.
    remembered_cues: BTreeMap<usize, (bool, Guidance)>,
    following_cue: bool,
    /// Corridors leaving the robot's node, from the last localization.
    openings: Vec<crate::world::Opening>,
    arrived_via: Option<usize>,
    edge_visits: Vec<u32>,
    blocked: BTreeSet<usize>,
    last_choice_reason: String,
    arrived: bool,
    // the topo-semantic map and the floor-plan belief
    topomap: TopoMap,
    belief: Option<Belief>,
    /// Odometry at the last junction, for motion updates.
    last_node_odometry: Option<Pose2>,
    /// A read sign's cues (odometry-frame bearings), applied when back on the graph.
    pending_sign: Option<Vec<(Cue, Vec<f64>)>>,
    localized_after_signs: Option<usize>,
    localized_correctly: Option<bool>,
    belief_samples: Vec<report::BeliefSample>,
    last_top: Option<(i64, i64)>,
    // accounting
    parser_calls: usize,
    halted: usize,
    path_length_m: f64,
    last_truth: Option<Pose2>,
    trajectory: Vec<[f64; 3]>,
    events: Vec<MissionEvent>,
    failure: Option<String>,
    recording: Vec<RecordedCall>,
    progress: Option<ProgressSink>,
    belief_sink: Option<BeliefSink>,
}

/// Everything a finished mission leaves behind.
pub struct MissionOutcome {
    pub report: MissionReport,
    pub recording: Vec<RecordedCall>,
    pub tick_log: Vec<TickLogEntry>,
    pub observations: Vec<SignObservation>,
    pub topomap: TopoMap,
}

/// Resolves a goal name against the floor plan's places.
pub fn resolve_goal(plan: &FloorPlan, goal: &str) -> Result<usize, MissionError> {
    match plan.find_place(goal) {
        Some((p, _)) => Ok(p),
        None => {
            let mut scored: Vec<(f64, &str)> = plan
                .places
                .iter()
                .map(|p| (place_name_similarity(goal, &p.name), p.name.as_str()))
                .collect();
            scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
            Err(MissionError::UnknownGoal {
                goal: goal.to_string(),
                map: plan.name.clone(),
                suggestions: scored.iter().take(3).map(|(_, n)| n.to_string()).collect(),
            })
        }
    }
}

/// The route node farthest (walking) from the goal, ties by id: a fixed, far start.
pub fn default_start(plan: &FloorPlan, goal_place: usize) -> Option<usize> {
    let d = plan.distances_to(&plan.places[goal_place].access_nodes);
    plan.route_nodes()
        .filter(|&n| d[n].is_finite())
        .max_by(|&a, &b| {
            d[a].total_cmp(&d[b])
                .then(plan.nodes[b].id.cmp(&plan.nodes[a].id))
        })
}

/// Along the start node's first walkable edge (by id).
pub fn default_heading_rad(plan: &FloorPlan, node: usize) -> f64 {
    plan.outgoing_walkable(node)
        .first()
        .and_then(|&e| plan.edge_bearing_deg(e))
        .unwrap_or(0.0)
        .to_radians()
}

impl<W: World> Mission<W> {
    pub fn new(
        plan: Arc<FloorPlan>,
        world: W,
        config: MissionConfig,
    ) -> Result<Mission<W>, MissionError> {
        let goal_place = resolve_goal(&plan, &config.goal)?;
        if plan.places[goal_place].access_nodes.is_empty() {
            return Err(MissionError::UnreachableGoal {
                goal: config.goal.clone(),
            });
        }
        if config.start_node >= plan.nodes.len() || !plan.is_route_node(config.start_node) {
            return Err(MissionError::BadStart(config.start_node));
        }
        let goal_distances = plan.distances_to(&plan.places[goal_place].access_nodes);
        let edges = plan.edges.len();
        Ok(Mission {
            goal_place,
            goal_distances,
            world,
            tick: 0,
            t_s: 0.0,
            sightings_cache: None,
            seen: BTreeSet::new(),
            read: BTreeSet::new(),
            attempts: BTreeMap::new(),
            target: None,
            viewpoint: None,
            last_reading: None,
            observations: Vec::new(),
            location: GraphLocation::Node {
                node: config.start_node,
            },
            odometry: None,
            planned: None,
            active_motion: None,
            guidance: None,
            remembered_cues: BTreeMap::new(),
            following_cue: false,
            openings: Vec::new(),
            arrived_via: None,
            edge_visits: vec![0; edges],
            blocked: BTreeSet::new(),
            last_choice_reason: String::new(),
            arrived: false,
            topomap: TopoMap::default(),
            belief: None,
            last_node_odometry: None,
            pending_sign: None,
            localized_after_signs: None,
            localized_correctly: None,
            belief_samples: Vec::new(),
            last_top: None,
            parser_calls: 0,
            halted: 0,
            path_length_m: 0.0,
            last_truth: None,
            trajectory: Vec::new(),
            events: Vec::new(),
            failure: None,
            recording: Vec::new(),
            progress: None,
            belief_sink: None,
            plan,
            config,
        })
    }

    /// Called with every event as it happens (the CLI prints them on stderr).
    pub fn on_event(&mut self, f: impl FnMut(&MissionEvent) + Send + 'static) {
        self.progress = Some(Box::new(f));
    }

    /// Called with every belief sample as it is taken (the ROS bridge publishes the top
    /// hypothesis as a pose).
    pub fn on_belief(&mut self, f: impl FnMut(&report::BeliefSample) + Send + 'static) {
        self.belief_sink = Some(Box::new(f));
    }

    /// Runs the tree until it finishes or time runs out.
    pub fn run(self, tree: &Behavior<Action>) -> MissionOutcome {
        self.run_returning_world(tree).0
    }

    /// Like [`Mission::run`], and hands the world back (a replay reports its divergences).
    pub fn run_returning_world(mut self, tree: &Behavior<Action>) -> (MissionOutcome, W) {
        let mut runner = TreeRunner::new(tree, self.config.tick_log);
        let goal_name = self.plan.places[self.goal_place].name.clone();
        self.event(
            "start",
            format!(
                "goal {goal_name:?}, strategy {}",
                self.config.strategy.name()
            ),
        );
        self.sample_truth();
        self.arrive_at_junction(false);
        let max_ticks = (self.config.max_time_s / self.config.dt_s).ceil() as u64;
        let stop_reason = loop {
            if self.tick >= max_ticks {
                runner.halt_all(&mut self);
                break "timeout".to_string();
            }
            self.tick += 1;
            let dt_s = self.config.dt_s;
            let status = runner.tick(&mut self, dt_s);
            self.t_s = self.tick as f64 * self.config.dt_s;
            self.sample_truth();
            if runner.livelocked() {
                runner.halt_all(&mut self);
                break "error: the tree looped without consuming time (livelock)".to_string();
            }
            match status {
                None | Some(Status::Running) => {}
                Some(Status::Success) if self.arrived => break "arrived".to_string(),
                Some(_) => break "gave_up".to_string(),
            }
        };
        let truth = self.last_truth.or(self.odometry);
        let near_goal = truth.is_some_and(|p| {
            self.plan.places[self.goal_place]
                .access_nodes
                .iter()
                .any(|&n| {
                    let node = &self.plan.nodes[n];
                    node.level == p.level
                        && p.distance_to(node.x_m, node.y_m) <= self.config.success_radius_m
                })
        });
        let success = self.arrived && near_goal && stop_reason == "arrived";
        let stop_reason = if stop_reason == "arrived" && !success {
            "gave_up".to_string()
        } else {
            stop_reason
        };
        match stop_reason.as_str() {
            "arrived" => self.event("arrived", format!("at {goal_name:?}")),
            "gave_up" => {
                let why = self
                    .failure
                    .clone()
                    .unwrap_or_else(|| "the tree finished without arriving".into());
                self.event("gave_up", why)
            }
            other => {
                let other = other.to_string();
                self.event("stopped", other)
            }
        }
        let shortest = self.goal_distances[self.config.start_node];
        let report = MissionReport {
            map: self.plan.name.clone(),
            goal: self.config.goal.clone(),
            seed: self.config.seed,
            strategy: self.config.strategy.name().to_string(),
            perception: self.config.perception.clone(),
            start_node: self.plan.nodes[self.config.start_node].id,
            success,
            stop_reason,
            path_length_m: round3(self.path_length_m),
            shortest_path_m: round3(shortest),
            spl: round3(spl(success, shortest, self.path_length_m)),
            sim_time_s: round3(self.t_s),
            ticks: runner.ticks(),
            signs_seen: self.seen.len(),
            signs_read: self.read.len(),
            parser_calls: self.parser_calls,
            localized_after_signs: self.localized_after_signs,
            localized_correctly: self.localized_correctly,
            belief: self.belief_samples,
            halted_actions: self.halted,
            events: self.events,
            trajectory: self.trajectory,
            vlm: None,
            rendered: None,
            ros: None,
        };
        let outcome = MissionOutcome {
            report,
            recording: self.recording,
            tick_log: runner.take_log(),
            observations: self.observations,
            topomap: self.topomap,
        };
        (outcome, self.world)
    }

    fn call(&mut self, request: WorldRequest) -> WorldResponse {
        let response = self.world.handle(&request);
        if self.config.record {
            self.recording.push(RecordedCall {
                tick: self.tick,
                request,
                response: response.clone(),
            });
        }
        response
    }

    fn event(&mut self, kind: &str, detail: String) {
        let e = MissionEvent {
            t_s: round3(self.t_s),
            kind: kind.to_string(),
            detail,
        };
        if let Some(p) = self.progress.as_mut() {
            p(&e);
        }
        self.events.push(e);
    }

    fn sample_truth(&mut self) {
        let pose = match self.call(WorldRequest::GroundTruth) {
            WorldResponse::GroundTruth { pose: Some(p) } => Some(p),
            _ => self.odometry,
        };
        if let (Some(p), Some(last)) = (pose, self.last_truth) {
            self.path_length_m += p.distance_to(last.x_m, last.y_m);
        }
        if let Some(p) = pose {
            if self.tick % 10 == 0 {
                self.trajectory
                    .push([round2(p.x_m), round2(p.y_m), p.level as f64]);
            }
        }
        self.last_truth = pose.or(self.last_truth);
    }

    fn sightings(&mut self) -> Vec<SignSighting> {
        if let Some((tick, s)) = &self.sightings_cache {
            if *tick == self.tick {
                return s.clone();
            }
        }
        let signs = match self.call(WorldRequest::Sightings) {
            WorldResponse::Sightings { signs } => signs,
            _ => Vec::new(),
        };
        self.sightings_cache = Some((self.tick, signs.clone()));
        signs
    }

    /// The sign the trigger fires on: nearest unread one not given up on.
    fn trigger_candidate(&mut self) -> Option<SignSighting> {
        if matches!(self.config.strategy, Strategy::Explore | Strategy::Oracle) {
            return None;
        }
        let sightings = self.sightings();
        for s in &sightings {
            self.seen.insert(s.sign_id);
        }
        // Only boards close by: a servo detour stays local, and a board seen down a
        // corridor is read when the robot gets near it.
        let range_m = self.config.trigger_range_m;
        sightings
            .into_iter()
            .filter(|s| s.distance_m <= range_m)
            .filter(|s| !self.read.contains(&s.sign_id))
            .filter(|s| {
                self.attempts.get(&s.sign_id).copied().unwrap_or(0) < self.config.max_parse_attempts
            })
            .min_by(|a, b| {
                a.distance_m
                    .total_cmp(&b.distance_m)
                    .then(a.sign_id.cmp(&b.sign_id))
            })
    }

    fn at_goal(&mut self) -> bool {
        let names = match self.call(WorldRequest::PlacePlates) {
            WorldResponse::PlacePlates { names } => names,
            _ => return false,
        };
        let goal = &self.plan.places[self.goal_place];
        names.iter().any(|n| {
            std::iter::once(&goal.name)
                .chain(&goal.aliases)
                .any(|g| place_name_similarity(n, g) >= PLACE_MATCH_THRESHOLD)
                && self.plan.find_place(n).map(|(p, _)| p) == Some(self.goal_place)
        })
    }

    fn localize(&mut self) {
        if let WorldResponse::Localized {
            odometry,
            location,
            openings,
        } = self.call(WorldRequest::Localize)
        {
            self.openings = openings;
            // A replayed or remote world may name places this floor plan does not have.
            let on_plan = match &location {
                GraphLocation::Node { node } => {
                    *node < self.plan.nodes.len() && self.plan.is_route_node(*node)
                }
                GraphLocation::Edge { edge, .. } => {
                    self.plan.edges.get(*edge).is_some_and(|e| e.walkable)
                }
                GraphLocation::OffGraph => true,
            };
            self.odometry = Some(odometry);
            if on_plan {
                self.location = location;
            } else {
                self.failure = Some(format!(
                    "the world reported a location that is not on this floor plan: {location:?}"
                ));
                self.location = GraphLocation::OffGraph;
            }
        }
    }

    fn give_up_attempt(&mut self, sign_id: i64, why: String) {
        *self.attempts.entry(sign_id).or_insert(0) += 1;
        self.event("parse_failed", format!("sign {sign_id}: {why}"));
        self.target = None;
        self.viewpoint = None;
    }

    /// Drives `command` for `action`. A different command is never sent while one is
    /// active: the old one is cancelled first, so the world runs at most one at a time.
    fn drive(&mut self, action: Action, command: MotionCommand, dt_s: f64) -> (Status, f64) {
        if self
            .active_motion
            .as_ref()
            .is_some_and(|(_, active)| *active != command)
        {
            self.call(WorldRequest::Stop);
        }
        self.active_motion = Some((action, command.clone()));
        match self.call(WorldRequest::Drive {
            command: command.clone(),
            dt_s,
        }) {
            WorldResponse::Motion {
                status: MotionStatus::Running,
            } => (Status::Running, 0.0),
            WorldResponse::Motion {
                status: MotionStatus::Done { used_s },
            } => {
                self.active_motion = None;
                self.motion_done(&command);
                (Status::Success, (dt_s - used_s).max(0.0))
            }
            WorldResponse::Motion {
                status: MotionStatus::Blocked { reason },
            } => {
                self.active_motion = None;
                if let MotionCommand::FollowEdge { edge } = command {
                    self.blocked.insert(edge);
                }
                self.planned = None;
                self.event("blocked", reason);
                (Status::Failure, dt_s)
            }
            other => {
                self.active_motion = None;
                self.planned = None;
                self.failure = Some(format!("world did not answer a motion command: {other:?}"));
                (Status::Failure, dt_s)
            }
        }
    }

    fn motion_done(&mut self, command: &MotionCommand) {
        match *command {
            MotionCommand::FollowEdge { edge } => {
                let e = &self.plan.edges[edge];
                // Lifts and stairs may cost more than their drawn length: count the cost.
                self.path_length_m += (e.cost_m - polyline_length(&e.points)).max(0.0);
                self.edge_visits[edge] += 1;
                self.arrived_via = Some(edge);
                let start = self.plan.edge_start(edge);
                if self
                    .guidance
                    .as_ref()
                    .is_some_and(|g| g.anchor_node == Some(start))
                {
                    self.guidance = None;
                    self.following_cue = true;
                }
                self.location = GraphLocation::Node {
                    node: self.plan.edge_end(edge),
                };
                self.planned = None;
                self.arrive_at_junction(true);
            }
            MotionCommand::RejoinGraph { .. } | MotionCommand::RejoinNearest => {
                self.arrived_via = None;
                self.planned = None;
                self.arrive_at_junction(true);
                if let GraphLocation::Node { node } = self.location {
                    self.anchor_guidance(node);
                }
            }
            MotionCommand::DriveToPose { .. } => {}
        }
    }

    /// The robot stands at a junction: a keyframe, and belief updates from the motion
    /// since the last junction, the corridors seen here, and a sign read on the way.
    fn arrive_at_junction(&mut self, moved: bool) {
        self.localize();
        let Some(odometry) = self.odometry else {
            return;
        };
        if !matches!(self.location, GraphLocation::Node { .. }) {
            return;
        }
        self.topomap.add_keyframe(round3(self.t_s), odometry);
        if self.config.strategy != Strategy::Signs {
            self.last_node_odometry = Some(odometry);
            return;
        }
        let belief = self
            .belief
            .get_or_insert_with(|| Belief::uniform(Arc::clone(&self.plan), odometry.level));
        if moved {
            if let Some(last) = self.last_node_odometry {
                belief.motion_update(
                    [odometry.x_m - last.x_m, odometry.y_m - last.y_m],
                    odometry.level,
                );
            }
        }
        let seen: Vec<SeenOpening> = self
            .openings
            .iter()
            .map(|o| SeenOpening {
                bearing_deg: o.bearing_deg,
                to_level: o.to_level,
            })
            .collect();
        belief.openings_update(&seen);
        if let Some(cues) = self.pending_sign.take() {
            belief.sign_update(&cues);
        }
        self.last_node_odometry = Some(odometry);
        if let WorldResponse::PlacePlates { names } = self.call(WorldRequest::PlacePlates) {
            if let Some(belief) = self.belief.as_mut() {
                belief.plate_update(&names);
            }
        }
        self.after_belief_update();
    }

    /// Records the belief's top hypothesis when it changes, and the first localization.
    fn after_belief_update(&mut self) {
        let Some(top) = self.belief.as_ref().map(Belief::top) else {
            return;
        };
        let key = (top.node_id, (top.yaw_deg / 10.0).round() as i64);
        let correct = self.hypothesis_correct(&top);
        if self.last_top != Some(key) {
            self.last_top = Some(key);
            self.event(
                "belief",
                format!(
                    "top hypothesis node {} yaw {:.0} deg p {:.2}",
                    top.node_id, top.yaw_deg, top.probability
                ),
            );
        }
        let sample = report::BeliefSample {
            t_s: round3(self.t_s),
            signs_read: self.read.len(),
            top_node: top.node_id,
            yaw_deg: round3(top.yaw_deg),
            probability: round3(top.probability),
            correct,
        };
        if let Some(sink) = self.belief_sink.as_mut() {
            sink(&sample);
        }
        self.belief_samples.push(sample);
        if self.localized_after_signs.is_none() && top.probability >= LOCALIZED_THRESHOLD {
            self.localized_after_signs = Some(self.read.len());
            self.localized_correctly = correct;
            self.event(
                "localized",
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
    fn hypothesis_correct(&mut self, top: &Hypothesis) -> Option<bool> {
        let truth = match self.call(WorldRequest::GroundTruth) {
            WorldResponse::GroundTruth { pose: Some(p) } => p,
            _ => return None,
        };
        let odometry = self.odometry?;
        let n = &self.plan.nodes[top.node];
        let true_yaw_deg = (truth.heading_rad - odometry.heading_rad).to_degrees();
        Some(
            truth.distance_to(n.x_m, n.y_m) <= 3.0
                && bearing_difference_deg(top.yaw_deg, true_yaw_deg) <= 45.0,
        )
    }

    /// The cue read last applies at the junction the robot rejoins the graph at; remember
    /// it there (a cue naming the goal is not replaced by one naming a nearby place).
    fn anchor_guidance(&mut self, node: usize) {
        let Some(g) = self.guidance.as_mut().filter(|g| g.anchor_node.is_none()) else {
            return;
        };
        g.anchor_node = Some(node);
        let g = g.clone();
        let keep_old = self
            .remembered_cues
            .get(&node)
            .is_some_and(|(old_names_goal, _)| *old_names_goal && !g.names_goal);
        if !keep_old {
            self.remembered_cues.insert(node, (g.names_goal, g));
        }
    }

    /// Heading the robot travels, degrees, odometry frame.
    fn travel_heading_deg(&self) -> Option<f64> {
        self.odometry.map(|p| p.heading_rad.to_degrees())
    }

    /// Bearing of the corridor `edge` leaving the robot's node, odometry frame.
    fn opening_bearing_deg(&self, edge: usize) -> Option<f64> {
        self.openings
            .iter()
            .find(|o| o.edge == edge)
            .and_then(|o| o.bearing_deg)
    }

    /// The floor-plan node the belief is confident the robot is at.
    fn localized_node(&self) -> Option<usize> {
        self.localized().map(|h| h.node)
    }

    fn localized(&self) -> Option<Hypothesis> {
        self.belief
            .as_ref()
            .map(Belief::top)
            .filter(|h| h.probability >= LOCALIZED_THRESHOLD)
    }

    /// Picks the next edge at a node, with the reason.
    fn choose_edge_at(&self, node: usize) -> Result<(usize, String), String> {
        let plan = &self.plan;
        let candidates: Vec<usize> = plan
            .outgoing_walkable(node)
            .into_iter()
            .filter(|e| !self.blocked.contains(e))
            .collect();
        if candidates.is_empty() {
            return Err(format!("dead end at node {}", plan.nodes[node].id));
        }
        if self.config.strategy == Strategy::Oracle {
            return candidates
                .iter()
                .copied()
                .filter(|&e| self.goal_distances[plan.edge_end(e)].is_finite())
                .min_by(|&a, &b| {
                    let ca = plan.edges[a].cost_m + self.goal_distances[plan.edge_end(a)];
                    let cb = plan.edges[b].cost_m + self.goal_distances[plan.edge_end(b)];
                    ca.total_cmp(&cb)
                        .then(plan.edges[a].id.cmp(&plan.edges[b].id))
                })
                .map(|e| (e, "shortest path".to_string()))
                .ok_or_else(|| "the goal is unreachable".to_string());
        }
        if let Some(top) = self.localized() {
            if let Some(first) = plan.first_edge_towards(top.node, &self.goal_distances) {
                let to_level = plan.nodes[plan.edge_end(first)].level;
                let pick = match plan.edge_bearing_deg(first) {
                    Some(b) => {
                        let want = wrap_deg(b - top.yaw_deg);
                        candidates
                            .iter()
                            .copied()
                            .filter_map(|e| {
                                self.opening_bearing_deg(e)
                                    .map(|ob| (e, bearing_difference_deg(ob, want)))
                            })
                            .filter(|(_, d)| *d <= 45.0)
                            .min_by(|a, b| a.1.total_cmp(&b.1))
                            .map(|(e, _)| e)
                    }
                    None => candidates.iter().copied().find(|&e| {
                        self.openings.iter().any(|o| {
                            o.edge == e && o.bearing_deg.is_none() && o.to_level == to_level
                        })
                    }),
                };
                if let Some(e) = pick {
                    return Ok((
                        e,
                        format!(
                            "localized at node {}: shortest path to the goal",
                            top.node_id
                        ),
                    ));
                }
            }
        }
        let reverse = self.arrived_via.and_then(|e| plan.reverse_edge(e));
        let heading = self.travel_heading_deg();
        let diff = |e: usize, bearing: f64| {
            self.opening_bearing_deg(e)
                .map_or(90.0, |b| bearing_difference_deg(b, bearing))
        };
        let level_of = |e: usize| {
            self.openings
                .iter()
                .find(|o| o.edge == e)
                .map(|o| o.to_level)
        };
        let here_level = self.odometry.map_or(0, |p| p.level);
        // Vertical moves: take the lift or stairs to the goal's level when one is here.
        let goal_level = plan.nodes[plan.places[self.goal_place].access_nodes[0]].level;
        if here_level != goal_level {
            if let Some(&e) = candidates.iter().find(|&&e| {
                level_of(e)
                    .is_some_and(|l| (l - goal_level).abs() < (here_level - goal_level).abs())
                    && self.edge_visits[e] < self.config.max_edge_visits
            }) {
                return Ok((e, format!("changing level towards level {goal_level}")));
            }
        }
        let guidance = self
            .guidance
            .as_ref()
            .filter(|g| g.anchor_node == Some(node))
            .or_else(|| self.remembered_cues.get(&node).map(|(_, g)| g));
        if let Some(g) = guidance {
            let best = candidates.iter().copied().min_by(|&a, &b| {
                let da = g
                    .bearings_deg
                    .iter()
                    .map(|&x| diff(a, x))
                    .fold(f64::INFINITY, f64::min);
                let db = g
                    .bearings_deg
                    .iter()
                    .map(|&x| diff(b, x))
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
                    .then(plan.edges[a].id.cmp(&plan.edges[b].id))
            });
            let matches_corridor = |e: usize| g.bearings_deg.iter().any(|&x| diff(e, x) <= 60.0);
            if let Some(e) = best.filter(|&e| {
                self.edge_visits[e] < self.config.max_edge_visits && matches_corridor(e)
            }) {
                return Ok((
                    e,
                    format!(
                        "cue {:?} {} on sign {}",
                        g.cue.place,
                        dir_text(&g.cue),
                        g.sign_id
                    ),
                ));
            }
        }
        let forward: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&e| Some(e) != reverse)
            .collect();
        if self.following_cue {
            if let Some(h) = heading {
                let straight = forward
                    .iter()
                    .copied()
                    .filter(|&e| diff(e, h) <= 60.0 && self.edge_visits[e] < 2)
                    .min_by(|&a, &b| {
                        diff(a, h)
                            .total_cmp(&diff(b, h))
                            .then(plan.edges[a].id.cmp(&plan.edges[b].id))
                    });
                if let Some(e) = straight {
                    return Ok((e, "keeping on the way the cue pointed".into()));
                }
            }
            if forward.len() == 1 && self.edge_visits[forward[0]] < 2 {
                return Ok((forward[0], "keeping on the way the cue pointed".into()));
            }
        }
        // Explore: a way never taken here, else back along known ways to the nearest
        // junction that still has one (the robot's own memory of where it has walked).
        let leaves_goal_level =
            |e: usize| here_level == goal_level && level_of(e).is_some_and(|l| l != goal_level);
        let fresh = candidates
            .iter()
            .copied()
            .filter(|&e| self.edge_visits[e] == 0 && !leaves_goal_level(e))
            .min_by_key(|&e| {
                (
                    Some(e) == reverse,
                    (heading.map_or(0.0, |h| diff(e, h)) * 10.0) as i64,
                    plan.edges[e].id,
                )
            });
        if let Some(e) = fresh {
            return Ok((e, "exploring a way not taken yet".into()));
        }
        match self.way_to_frontier(node) {
            Some(e) => Ok((e, "heading back to ways not taken yet".into())),
            None => Err("explored every reachable way without finding the goal".into()),
        }
    }

    /// The cue to follow from a reading: one naming the goal; else the one naming the
    /// place the floor plan puts nearest the goal, if that place is nearer the goal than
    /// the sign is. The second value names that place when it is not the goal.
    fn best_cue(&self, cues: &[Cue]) -> Option<(Cue, Option<String>)> {
        let directional = |c: &&Cue| c.dir.iter().any(|d| d.navigation_offset_deg().is_some());
        if let Some(c) = cues
            .iter()
            .filter(directional)
            .find(|c| self.plan.find_place(&c.place).map(|(p, _)| p) == Some(self.goal_place))
        {
            return Some((c.clone(), None));
        }
        if self.config.strategy == Strategy::Mapless {
            return None;
        }
        // Without a floor-plan position, any listed place nearer the goal than the
        // farthest point of the map is worth heading for.
        let here = self
            .localized_node()
            .map_or(f64::INFINITY, |n| self.goal_distances[n]);
        cues.iter()
            .filter(directional)
            .filter_map(|c| {
                let (p, _) = self.plan.find_place(&c.place)?;
                let d = self.plan.places[p]
                    .access_nodes
                    .iter()
                    .map(|&n| self.goal_distances[n])
                    .fold(f64::INFINITY, f64::min);
                (d < here).then_some((d, c))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.place.cmp(&b.1.place)))
            .map(|(_, c)| {
                (
                    c.clone(),
                    self.plan
                        .find_place(&c.place)
                        .map(|(p, _)| self.plan.places[p].name.clone()),
                )
            })
    }

    /// First edge of the shortest path over walked edges to a node with an untaken way,
    /// preferring untaken ways on the goal's level.
    fn way_to_frontier(&self, from: usize) -> Option<usize> {
        let goal_level = self.plan.nodes[self.plan.places[self.goal_place].access_nodes[0]].level;
        self.way_to_frontier_on(from, Some(goal_level))
            .or_else(|| self.way_to_frontier_on(from, None))
    }

    fn way_to_frontier_on(&self, from: usize, level: Option<i64>) -> Option<usize> {
        let plan = &self.plan;
        let is_frontier = |n: usize| {
            level.is_none_or(|l| plan.nodes[n].level == l)
                && plan
                    .outgoing_walkable(n)
                    .iter()
                    .any(|e| self.edge_visits[*e] == 0 && !self.blocked.contains(e))
        };
        let mut dist = vec![f64::INFINITY; plan.nodes.len()];
        let mut first: Vec<Option<usize>> = vec![None; plan.nodes.len()];
        let mut heap = std::collections::BinaryHeap::new();
        dist[from] = 0.0;
        heap.push((std::cmp::Reverse(OrderedCost(0.0)), from));
        while let Some((std::cmp::Reverse(OrderedCost(d)), n)) = heap.pop() {
            if d > dist[n] {
                continue;
            }
            if n != from && is_frontier(n) {
                return first[n];
            }
            for e in plan.outgoing_walkable(n) {
                if self.edge_visits[e] == 0 || self.blocked.contains(&e) {
                    continue;
                }
                let m = plan.edge_end(e);
                let nd = d + plan.edges[e].cost_m;
                if nd < dist[m] {
                    dist[m] = nd;
                    first[m] = if n == from { Some(e) } else { first[n] };
                    heap.push((std::cmp::Reverse(OrderedCost(nd)), m));
                }
            }
        }
        None
    }
}

#[derive(Clone, Copy, PartialEq)]
struct OrderedCost(f64);
impl Eq for OrderedCost {}
impl PartialOrd for OrderedCost {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrderedCost {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn dir_text(cue: &Cue) -> String {
    cue.dir
        .iter()
        .map(|d| d.label())
        .collect::<Vec<_>>()
        .join("/")
}

impl<W: World> ActionExecutor for Mission<W> {
    fn tick_action(&mut self, action: Action, dt_s: f64) -> (Status, f64) {
        match action {
            Action::AtGoal => (
                if self.at_goal() {
                    Status::Success
                } else {
                    Status::Failure
                },
                dt_s,
            ),
            Action::WaitUntilAtGoal => {
                if self.at_goal() {
                    (Status::Success, dt_s)
                } else {
                    (Status::Running, dt_s)
                }
            }
            Action::SignTriggered => match self.trigger_candidate() {
                Some(s) => {
                    if self.target.as_ref().map(|t| t.sign_id) != Some(s.sign_id) {
                        self.event(
                            "sign_seen",
                            format!(
                                "sign {} at {:.1} m, {:.0} deg off its normal",
                                s.sign_id, s.distance_m, s.view_angle_deg
                            ),
                        );
                        self.viewpoint = None;
                    }
                    self.target = Some(s);
                    (Status::Success, dt_s)
                }
                None => (Status::Failure, dt_s),
            },
            Action::WatchForSigns => match self.trigger_candidate() {
                Some(_) => (Status::Success, dt_s),
                None => (Status::Running, dt_s),
            },
            Action::DetectSign => {
                let Some(id) = self.target.as_ref().map(|t| t.sign_id) else {
                    return (Status::Failure, dt_s);
                };
                match self.sightings().into_iter().find(|s| s.sign_id == id) {
                    Some(s) => {
                        self.target = Some(s);
                        (Status::Success, dt_s)
                    }
                    None => {
                        self.give_up_attempt(id, "lost from view before detection".into());
                        (Status::Failure, dt_s)
                    }
                }
            }
            Action::ServoToSign => {
                let Some(target) = self.target.clone() else {
                    return (Status::Failure, dt_s);
                };
                if self.viewpoint.is_none() {
                    match canonical_viewpoint(
                        &target.plane,
                        &self.config.intrinsics,
                        &self.config.servo,
                    ) {
                        Ok(vp) => self.viewpoint = Some(vp),
                        Err(e) => {
                            self.give_up_attempt(target.sign_id, format!("no viewpoint: {e}"));
                            return (Status::Failure, dt_s);
                        }
                    }
                }
                let Some(vp) = self.viewpoint else {
                    return (Status::Failure, dt_s);
                };
                let command = MotionCommand::DriveToPose {
                    x_m: vp.x_m,
                    y_m: vp.y_m,
                    heading_rad: vp.heading_rad,
                };
                self.drive(Action::ServoToSign, command, dt_s)
            }
            Action::ParseSign => {
                let Some(target) = self.target.clone() else {
                    return (Status::Failure, dt_s);
                };
                self.parser_calls += 1;
                match self.call(WorldRequest::ReadSign {
                    sign_id: target.sign_id,
                }) {
                    WorldResponse::Reading {
                        result: Ok(reading),
                    } => {
                        self.read.insert(target.sign_id);
                        let cues: Vec<String> = reading
                            .cues
                            .iter()
                            .map(|c| format!("{} {}", c.place, dir_text(c)))
                            .collect();
                        self.event(
                            "sign_read",
                            format!(
                                "sign {}: {} cues [{}]",
                                target.sign_id,
                                reading.cues.len(),
                                cues.join(", ")
                            ),
                        );
                        self.last_reading = Some((target, reading));
                        (Status::Success, dt_s)
                    }
                    WorldResponse::Reading { result: Err(e) } => {
                        self.give_up_attempt(target.sign_id, e);
                        (Status::Failure, dt_s)
                    }
                    other => {
                        self.give_up_attempt(target.sign_id, format!("no answer: {other:?}"));
                        (Status::Failure, dt_s)
                    }
                }
            }
            Action::UpdateMap => {
                let Some((sighting, reading)) = self.last_reading.take() else {
                    return (Status::Failure, dt_s);
                };
                let plane = &sighting.plane;
                let facing_deg = plane.normal[1].atan2(plane.normal[0]).to_degrees();
                let level = self.odometry.map_or(0, |p| p.level);
                let with_bearings: Vec<(Cue, Vec<f64>)> = reading
                    .cues
                    .iter()
                    .map(|c| {
                        let b = c
                            .dir
                            .world_bearings_deg(facing_deg)
                            .into_iter()
                            .map(round3)
                            .collect();
                        (c.clone(), b)
                    })
                    .collect();
                let viewpoint = self.odometry.unwrap_or(Pose2 {
                    x_m: 0.0,
                    y_m: 0.0,
                    heading_rad: 0.0,
                    level,
                });
                let plan_for_names =
                    (self.config.strategy != Strategy::Mapless).then_some(&*self.plan);
                self.topomap.add_sign(
                    plan_for_names,
                    round3(self.t_s),
                    sighting.sign_id,
                    viewpoint,
                    round3(facing_deg),
                    &with_bearings,
                );
                self.pending_sign = Some(with_bearings);
                if let Some((cue, via)) = self.best_cue(&reading.cues) {
                    let bearings = cue.dir.world_bearings_deg(facing_deg);
                    if !bearings.is_empty() {
                        let what = match &via {
                            None => "the goal".to_string(),
                            Some(name) => format!("{name:?}, the listed place nearest the goal"),
                        };
                        self.event(
                            "goal_cue",
                            format!(
                                "sign {} says {:?} is {} (bearing {:.0} deg, odometry frame): following it to {what}",
                                sighting.sign_id,
                                cue.place,
                                dir_text(&cue),
                                bearings[0]
                            ),
                        );
                        self.guidance = Some(Guidance {
                            anchor_node: None,
                            names_goal: via.is_none(),
                            bearings_deg: bearings,
                            sign_id: sighting.sign_id,
                            cue,
                        });
                        self.following_cue = false;
                    }
                }
                self.observations.push(SignObservation {
                    t_s: round3(self.t_s),
                    sign_id: sighting.sign_id,
                    pose: self.odometry.unwrap_or(Pose2 {
                        x_m: 0.0,
                        y_m: 0.0,
                        heading_rad: 0.0,
                        level,
                    }),
                    true_pose: self.last_truth,
                    plane: sighting.plane.clone(),
                    reading,
                });
                self.target = None;
                self.viewpoint = None;
                (Status::Success, dt_s)
            }
            Action::ChooseGoal => {
                self.localize();
                let (command, reason) = match self.location.clone() {
                    GraphLocation::OffGraph => (
                        MotionCommand::RejoinNearest,
                        "back to the route graph".to_string(),
                    ),
                    GraphLocation::Edge { edge, .. } => (
                        MotionCommand::FollowEdge { edge },
                        self.last_choice_reason.clone(),
                    ),
                    GraphLocation::Node { node } => match self.choose_edge_at(node) {
                        Ok((edge, reason)) => (MotionCommand::FollowEdge { edge }, reason),
                        Err(why) => {
                            self.failure = Some(why);
                            return (Status::Failure, dt_s);
                        }
                    },
                };
                if self.planned.as_ref() != Some(&command) {
                    if reason != self.last_choice_reason {
                        let target = match &command {
                            MotionCommand::FollowEdge { edge } => format!(
                                "edge {} to node {}",
                                self.plan.edges[*edge].id, self.plan.edges[*edge].end_id
                            ),
                            MotionCommand::RejoinGraph { node } => {
                                format!("node {}", self.plan.nodes[*node].id)
                            }
                            MotionCommand::RejoinNearest => "the nearest route node".into(),
                            MotionCommand::DriveToPose { .. } => "a pose".into(),
                        };
                        self.event("goal_chosen", format!("{target}: {reason}"));
                    }
                    self.last_choice_reason = reason;
                    self.planned = Some(command);
                }
                (Status::Success, dt_s)
            }
            Action::FollowGoal => match self.planned.clone() {
                Some(command) => self.drive(Action::FollowGoal, command, dt_s),
                None => (Status::Failure, dt_s),
            },
            Action::DeclareArrival => {
                if self.at_goal() {
                    self.call(WorldRequest::Stop);
                    self.active_motion = None;
                    self.arrived = true;
                    (Status::Success, dt_s)
                } else {
                    (Status::Failure, dt_s)
                }
            }
        }
    }

    fn halt_action(&mut self, action: Action) {
        self.halted += 1;
        if action.is_motion()
            && self
                .active_motion
                .as_ref()
                .is_some_and(|(a, _)| *a == action)
        {
            self.call(WorldRequest::Stop);
            self.active_motion = None;
        }
        if action == Action::ServoToSign {
            self.viewpoint = None;
        }
        self.event("halted", action.name().to_string());
    }
}
