//! A mission: the tree's actions acting on a [`World`], the sign-following navigation
//! they use, and the report. The mission sees the world only through `WorldRequest`s,
//! which is why the same mission runs in simulation, in replay and on a robot.
//!
//! Here: the mission's state, the run loop, world calls and the action dispatch;
//! configuration, goals, junction arrival, motion, attention, navigation, accounting and
//! the report are submodules.

mod accounting;
mod arrival;
mod arrow_grounding;
mod attention;
mod config;
mod cue_trail;
mod goal;
mod junction_arrival;
mod level_search;
mod local_rules;
mod motion;
pub(crate) mod navigator;
pub mod report;
mod sign_tour;

pub use arrival::SURE_ARRIVAL;
pub use config::{
    MissionConfig, MissionError, Strategy, DEFAULT_SKIP_BOARDS_WHEN_SURE, MAX_TICKS,
    READ_EVERY_BOARD,
};
pub use goal::{default_heading_rad, default_start, resolve_goal};

use crate::bt::{Action, ActionExecutor, Behavior, Status, TickLogEntry, TreeRunner};
use crate::cue::Cue;
use crate::floorplan::FloorPlan;
use crate::geometry::Pose2;
use crate::servo::Viewpoint;
use crate::topomap::belief::{Belief, Hypothesis, SeenOpening, LOCALIZED_THRESHOLD};
use crate::topomap::junctions::JunctionMemory;
use crate::topomap::TopoMap;
use crate::world::{
    Location, MotionCommand, Opening, SignPlane, SignReading, SignSighting, World, WorldRequest,
    WorldResponse,
};
use report::{round3, EventKind, MissionEvent, MissionReport, StopReason};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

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
    pub track_id: i64,
    /// Odometry frame.
    pub pose: Pose2,
    /// Map frame, where the world knows it (simulation): for pictures and scoring.
    pub true_pose: Option<Pose2>,
    pub plane: SignPlane,
    pub reading: SignReading,
    /// The cue of `reading` the robot followed (an index into its cues), if it followed
    /// one: the goal's, or the place on the way it headed for (a landing, a part of the
    /// building, the listed place nearest the goal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub followed: Option<usize>,
}

/// Where a cue naming the goal says to go.
#[derive(Clone, Debug, PartialEq)]
struct Guidance {
    /// The junction (the robot's own, `JunctionMemory`) the cue applies at: set when the
    /// robot is back at a junction after reading it.
    anchor_junction: Option<usize>,
    names_goal: bool,
    /// What the cue leads to, as the trail of ways tried towards it knows it.
    target: cue_trail::TrailTarget,
    bearings_deg: Vec<f64>,
    /// The bearings other boards read at the same junction give the same target (at most
    /// [`MAX_BOARDS_FUSED`]): each arrow is drawn to the nearest 45 degrees, so boards
    /// facing different approaches narrow the way down together.
    other_boards_deg: Vec<Vec<f64>>,
    track_id: i64,
    cue: Cue,
}

impl Guidance {
    /// The bearings every board behind this guidance gives its target, this one's among
    /// them, for a guidance read next at the same junction (at most [`MAX_BOARDS_FUSED`]
    /// less one: the newer board is the last).
    fn boards_deg(&self) -> Vec<Vec<f64>> {
        let mut boards = self.other_boards_deg.clone();
        boards.push(self.bearings_deg.clone());
        boards.truncate(MAX_BOARDS_FUSED - 1);
        boards
    }
}

/// Times a mission goes back for a goal plate it read on the way and did not find.
const MAX_DOOR_DETOURS: u32 = 3;

/// Boards of one junction whose arrows for one target are weighed together.
const MAX_BOARDS_FUSED: usize = 8;

/// Receives every mission event as it happens.
pub type ProgressSink = Box<dyn FnMut(&MissionEvent) + Send>;

/// Receives every recorded world call as it is made (recordings are streamed).
pub type RecordSink = Box<dyn FnMut(&RecordedCall) + Send>;

/// Receives every tick-log entry at the end of its tick.
pub type TickLogSink = Box<dyn FnMut(&TickLogEntry) + Send>;

/// Receives every belief sample (the floor-plan hypothesis at the top) as it is taken.
pub type BeliefSink = Box<dyn FnMut(&report::BeliefSample) + Send>;

/// Receives the belief's mass on every node at each update (for pictures and live views).
pub type BeliefMassSink = Box<dyn FnMut(&BeliefSnapshot) + Send>;

pub struct Mission<W: World> {
    plan: Arc<FloorPlan>,
    world: W,
    config: MissionConfig,
    goal_place: usize,
    goal_distances: Vec<f64>,
    /// Floor-plan edges (indices) the robot found closed while localized: planning goes
    /// around them (`goal_distances` is recomputed without them).
    closed_plan_edges: std::collections::BTreeSet<usize>,
    /// The shortest travel from the start to the goal (`FloorPlan::travel_m`), the SPL
    /// reference: the same length the world counts as driven.
    shortest_travel_m: f64,
    tick: u64,
    t_s: f64,
    // perception
    sightings_cache: Option<(u64, Vec<SignSighting>)>,
    /// Since when the camera has not answered, while it does not.
    camera_out_since: Option<f64>,
    seen: BTreeSet<i64>,
    read: BTreeSet<i64>,
    attempts: BTreeMap<i64, u32>,
    target: Option<SignSighting>,
    viewpoint: Option<Viewpoint>,
    last_reading: Option<(SignSighting, SignReading)>,
    pub observations: Vec<SignObservation>,
    // navigation
    location: Location,
    odometry: Option<Pose2>,
    planned: Option<MotionCommand>,
    /// The motion action whose command the world is executing, and that command.
    active_motion: Option<(Action, MotionCommand)>,
    guidance: Option<Guidance>,
    /// The best cue read for each junction (the robot's own junction ids), remembered: a
    /// world bearing stays true whichever way the robot comes back.
    remembered_cues: BTreeMap<usize, (bool, Guidance)>,
    following_cue: bool,
    /// The junction and way the robot last set off along.
    last_departure: Option<(usize, usize)>,
    /// The goal's plate was read on the way from junction `.0` along way `.1` and not
    /// found at the junction `.2` the robot came to: the door is on a look-alike way
    /// beside that one (a door on the corridor's own line). Back at `.0`, that way.
    door_passed: Option<(usize, usize, usize)>,
    /// Times the robot went back for a plate it passed (at most [`MAX_DOOR_DETOURS`]).
    door_detours: u32,
    /// The ways walked since a board last named the target being followed.
    trail: cue_trail::CueTrail,
    /// Corridors seen leaving the robot's junction, from the last localization there, and
    /// the way of the robot's memory each one is.
    openings: Vec<Opening>,
    opening_ways: Vec<usize>,
    /// The junction the robot stands at (or last stood at), in its own memory.
    junction: Option<usize>,
    /// The junction and way the corridor being walked was taken from.
    leaving: Option<(usize, usize)>,
    /// The robot's own memory of junctions and the ways between them.
    junctions: JunctionMemory,
    last_choice_reason: String,
    /// Whether the robot stands at its goal: plates read, the look round (`arrival`).
    arrival: arrival::Arrival,
    arrived: bool,
    /// How far along the corridor being taken the belief expects the next junction.
    expect_next_m: Option<f64>,
    // the topo-semantic map and the floor-plan belief
    topomap: TopoMap,
    belief: Option<Belief>,
    /// Odometry at the last junction, for motion updates.
    last_node_odometry: Option<Pose2>,
    /// Read signs' cues (odometry-frame bearings), in read order, applied when back on
    /// the graph (every one: a second board read before the junction used to replace the
    /// first, whose evidence was then lost to the belief).
    pending_signs: Vec<PendingSign>,
    /// With no floor plan: what each level's boards said of the goal (`level_search`).
    level_search: level_search::LevelSearch,
    /// With no floor plan: the parts of the building followed while no board names the
    /// goal (`sign_tour`).
    tour: sign_tour::SignTour,
    localized_after_signs: Option<usize>,
    /// The update that last put the belief over the localization threshold (junctions,
    /// boards, plates); reported with the first localization.
    localizing_cue: Option<&'static str>,
    localized_by: Option<&'static str>,
    localized_correctly: Option<bool>,
    belief_samples: Vec<report::BeliefSample>,
    belief_snapshots: Vec<BeliefSnapshot>,
    /// The world's truth taken for the last belief sample (scoring and pictures only).
    truth_at_sample: Option<Pose2>,
    /// The sign reader or camera did not answer: when it started, when to ask again.
    outage: Option<Outage>,
    /// Since when the sign reader has been down for longer than `OUTAGE_GIVE_UP_S`: later
    /// boards try it once each instead of waiting the whole outage out again.
    reader_down_since_s: Option<f64>,
    motion_retry: Option<motion::MotionRetry>,
    outage_wait_s: f64,
    /// Boards the belief found the plan disagreeing with (tracker ids): left out.
    suspect_signs: Vec<i64>,
    belief_cost: BeliefCost,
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
    /// Every sink given (`on_event`, `on_belief`, ...), each called in the order added.
    progress: Vec<ProgressSink>,
    belief_sink: Vec<BeliefSink>,
    belief_mass_sink: Vec<BeliefMassSink>,
    record_sink: Vec<RecordSink>,
    tick_log_sink: Vec<TickLogSink>,
    /// Set from outside (a signal handler) to stop the run with a partial report.
    stop_flag: Option<Arc<AtomicBool>>,
}

/// Everything a finished mission leaves behind.
pub struct MissionOutcome {
    pub report: MissionReport,
    pub recording: Vec<RecordedCall>,
    pub tick_log: Vec<TickLogEntry>,
    pub observations: Vec<SignObservation>,
    pub topomap: TopoMap,
    /// The belief after every update, when `keep_belief_snapshots` asked for it.
    pub belief_snapshots: Vec<BeliefSnapshot>,
    /// Wall-clock cost of the belief updates (kept out of the report, which is the same
    /// on every run of a seed).
    pub belief_cost: BeliefCost,
}

/// How many junction updates of the belief (motion, openings, sign, plates) a mission
/// made and the wall-clock seconds they took together.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BeliefCost {
    pub updates: usize,
    pub total_s: f64,
}

/// A read board (tracker id) and its cues with odometry-frame bearings, waiting for the
/// belief update at the next junction.
pub(super) type PendingSign = (i64, Vec<(Cue, Vec<f64>)>);

/// An outage being waited out: since when, when to ask again, and the current back-off.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Outage {
    since_s: f64,
    next_try_s: f64,
    backoff_s: f64,
}

/// First wait after an outage is met, seconds; doubled on each refusal up to the cap.
const OUTAGE_FIRST_WAIT_S: f64 = 5.0;
const OUTAGE_MAX_WAIT_S: f64 = 30.0;
/// An outage longer than this is given up on (the sign is skipped).
const OUTAGE_GIVE_UP_S: f64 = 180.0;

/// The belief over the floor plan at one moment: the mass on each node (summed over the
/// odometry frame's yaw), for pictures of how localization narrowed.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefSnapshot {
    pub t_s: f64,
    pub signs_read: usize,
    /// (node index, probability), most probable first; nodes under 0.001 left out.
    pub node_mass: Vec<(usize, f64)>,
    /// Where the robot truly was, where the world knows it (simulation).
    pub true_pose: Option<Pose2>,
}

impl<W: World> Mission<W> {
    pub fn new(
        plan: Arc<FloorPlan>,
        world: W,
        config: MissionConfig,
    ) -> Result<Mission<W>, MissionError> {
        config.validate()?;
        let goal_place = resolve_goal(&plan, &config.goal)?;
        // A goal whose name several places share ("Toilets" on each floor) is whichever
        // of them is nearest, as it is for a visitor asking for it.
        let goal_nodes = plan.namesake_access_nodes(goal_place);
        if goal_nodes.is_empty() {
            return Err(MissionError::UnreachableGoal {
                goal: config.goal.clone(),
            });
        }
        if config.start_node >= plan.nodes.len() || !plan.is_route_node(config.start_node) {
            return Err(MissionError::BadStart(config.start_node));
        }
        let goal_distances = plan.distances_to(&goal_nodes);
        // A run that cannot fail or cannot succeed is refused, not scored.
        let start_id = plan.nodes[config.start_node].id;
        let to_goal = goal_distances[config.start_node];
        if to_goal == 0.0 {
            return Err(MissionError::StartAtGoal {
                goal: config.goal.clone(),
                start_id,
            });
        }
        if !to_goal.is_finite() {
            return Err(MissionError::UnreachableFromStart {
                goal: config.goal.clone(),
                start_id,
            });
        }
        let shortest_travel_m = plan.travel_distances_to(&goal_nodes)[config.start_node];
        Ok(Mission {
            goal_place,
            goal_distances,
            closed_plan_edges: std::collections::BTreeSet::new(),
            shortest_travel_m,
            world,
            tick: 0,
            t_s: 0.0,
            sightings_cache: None,
            camera_out_since: None,
            seen: BTreeSet::new(),
            read: BTreeSet::new(),
            attempts: BTreeMap::new(),
            target: None,
            viewpoint: None,
            last_reading: None,
            observations: Vec::new(),
            location: Location::Junction,
            odometry: None,
            planned: None,
            active_motion: None,
            guidance: None,
            remembered_cues: BTreeMap::new(),
            following_cue: false,
            last_departure: None,
            door_passed: None,
            door_detours: 0,
            trail: cue_trail::CueTrail::default(),
            openings: Vec::new(),
            opening_ways: Vec::new(),
            junction: None,
            leaving: None,
            junctions: JunctionMemory::default(),
            last_choice_reason: String::new(),
            arrival: arrival::Arrival::default(),
            arrived: false,
            expect_next_m: None,
            topomap: TopoMap::default(),
            belief: None,
            last_node_odometry: None,
            pending_signs: Vec::new(),
            level_search: level_search::LevelSearch::default(),
            tour: sign_tour::SignTour::default(),
            localized_after_signs: None,
            localizing_cue: None,
            localized_by: None,
            localized_correctly: None,
            belief_samples: Vec::new(),
            belief_snapshots: Vec::new(),
            truth_at_sample: None,
            outage: None,
            reader_down_since_s: None,
            motion_retry: None,
            outage_wait_s: 0.0,
            suspect_signs: Vec::new(),
            belief_cost: BeliefCost::default(),
            last_top: None,
            parser_calls: 0,
            halted: 0,
            path_length_m: 0.0,
            last_truth: None,
            trajectory: Vec::new(),
            events: Vec::new(),
            failure: None,
            recording: Vec::new(),
            progress: Vec::new(),
            belief_sink: Vec::new(),
            belief_mass_sink: Vec::new(),
            record_sink: Vec::new(),
            tick_log_sink: Vec::new(),
            stop_flag: None,
            plan,
            config,
        })
    }

    /// Called with every event as it happens (the CLI prints them on stderr). Each `on_*`
    /// adds a sink: several can follow one run (a recording and an MCAP file).
    pub fn on_event(&mut self, f: impl FnMut(&MissionEvent) + Send + 'static) {
        self.progress.push(Box::new(f));
    }

    /// Called with every belief sample as it is taken (the ROS bridge publishes the top
    /// hypothesis as a pose).
    pub fn on_belief(&mut self, f: impl FnMut(&report::BeliefSample) + Send + 'static) {
        self.belief_sink.push(Box::new(f));
    }

    /// Called with the belief's mass on every node (above 0.001) at each update, as
    /// `keep_belief_snapshots` keeps it, without keeping it.
    pub fn on_belief_mass(&mut self, f: impl FnMut(&BeliefSnapshot) + Send + 'static) {
        self.belief_mass_sink.push(Box::new(f));
    }

    /// Streams the recording: every world call goes to `f` as it is made, and is not
    /// kept in memory (`MissionOutcome::recording` stays empty).
    pub fn on_record(&mut self, f: impl FnMut(&RecordedCall) + Send + 'static) {
        self.record_sink.push(Box::new(f));
        self.config.record = true;
    }

    /// Streams the tick log: each tick's entries go to `f` when the tick ends.
    pub fn on_tick_log(&mut self, f: impl FnMut(&TickLogEntry) + Send + 'static) {
        self.tick_log_sink.push(Box::new(f));
        self.config.tick_log = true;
    }

    /// The run stops (with a partial report, stop reason `interrupted`) once `flag` is set.
    pub fn stop_when(&mut self, flag: Arc<AtomicBool>) {
        self.stop_flag = Some(flag);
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
            EventKind::Start,
            format!(
                "goal {goal_name:?}, strategy {}",
                self.config.strategy.name()
            ),
        );
        self.sample_truth();
        self.arrive_at_junction(false, None);
        let max_ticks = (self.config.max_time_s / self.config.dt_s).ceil() as u64;
        let started = std::time::Instant::now();
        let stop = loop {
            if self.tick >= max_ticks {
                runner.halt_all(&mut self);
                break StopReason::Timeout;
            }
            if self
                .stop_flag
                .as_ref()
                .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
            {
                runner.halt_all(&mut self);
                break StopReason::Interrupted;
            }
            if self
                .config
                .max_wall_s
                .is_some_and(|w| started.elapsed().as_secs_f64() >= w)
            {
                runner.halt_all(&mut self);
                break StopReason::WallTimeLimit;
            }
            self.tick += 1;
            let dt_s = self.config.dt_s;
            let status = runner.tick(&mut self, dt_s);
            self.world.end_tick(dt_s);
            if !self.tick_log_sink.is_empty() {
                for entry in runner.take_log() {
                    self.tick_log_sink.iter_mut().for_each(|sink| sink(&entry));
                }
            }
            self.t_s = self.tick as f64 * self.config.dt_s;
            self.sample_truth();
            if runner.livelocked() {
                runner.halt_all(&mut self);
                break StopReason::Livelock;
            }
            match status {
                None | Some(Status::Running) => {}
                Some(Status::Success) if self.arrived => break StopReason::Arrived,
                Some(_) => break StopReason::GaveUp,
            }
        };
        self.finish(runner, stop)
    }

    fn call(&mut self, request: WorldRequest) -> WorldResponse {
        let response = self.world.handle(&request);
        if self.config.record {
            let call = RecordedCall {
                tick: self.tick,
                request,
                response: response.clone(),
            };
            if self.record_sink.is_empty() {
                self.recording.push(call);
            } else {
                self.record_sink.iter_mut().for_each(|sink| sink(&call));
            }
        }
        response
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
            Action::SignTriggered => self.sign_triggered(dt_s),
            Action::WatchForSigns => self.watch_for_signs(dt_s),
            Action::DetectSign => self.detect_sign(dt_s),
            Action::ServoToSign => self.servo_to_sign(dt_s),
            Action::ParseSign => self.parse_sign(dt_s),
            Action::UpdateMap => self.update_map(dt_s),
            Action::ChooseGoal => self.choose_goal(dt_s),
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
        self.event(EventKind::Halted, action.name().to_string());
    }
}
