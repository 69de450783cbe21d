//! Property tests of tree transitions: random trees from the action vocabulary, run by the
//! real mission and runner against a scripted world whose per-tick outcomes are random
//! (signs appear and vanish, parses fail or return garbage, servo never arrives, paths
//! are blocked, the goal is reached).

use proptest::prelude::*;
use signnav::bt::{
    parse_tree, validate_tree, Action, ActionExecutor, Behavior, Status, TickLogEntry, TreeRunner,
};
use signnav::cue::{Cue, Direction};
use signnav::floorplan::{parse_floor_plan, FloorPlan, DEFAULT_MAP_GEOJSON};
use signnav::geometry::Pose2;
use signnav::mission::report::MissionReport;
use signnav::mission::{Mission, MissionConfig, Strategy as NavStrategy};
use signnav::world::*;
use std::sync::Arc;

#[derive(Clone, Debug)]
struct TickScript {
    sign_visible: bool,
    parse: u8, // 0 ok, 1 error, 2 garbage
    servo_arrives: bool,
    edge_blocked: bool,
    at_goal: bool,
}

fn tick_script() -> impl Strategy<Value = TickScript> {
    (
        any::<bool>(),
        0u8..3,
        any::<bool>(),
        prop::bool::weighted(0.15),
        prop::bool::weighted(0.1),
    )
        .prop_map(
            |(sign_visible, parse, servo_arrives, edge_blocked, at_goal)| TickScript {
                sign_visible,
                parse,
                servo_arrives,
                edge_blocked,
                at_goal,
            },
        )
}

/// Where the scripted robot is on the plan (the world's own business).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scripted {
    Node(usize),
    Edge(usize),
    Off,
}

/// A world that follows a script, and checks the rules a robot's motion layer needs.
struct ScriptedWorld {
    plan: Arc<FloorPlan>,
    script: Vec<TickScript>,
    tick: usize,
    node: usize,
    goal_node: usize,
    location: Scripted,
    active: Option<MotionCommand>,
    saw_sign_since_read: bool,
    last_done_tick: usize,
    violations: Vec<String>,
    /// Whether the last door-plate answer put the robot at the goal: arrival may only be
    /// declared on the world's word, or where the robot truly stands at the goal's node
    /// (a sure belief arrives there after a look round, as at a wing with no plate).
    plates_said_goal: bool,
}

impl ScriptedWorld {
    fn now(&self) -> &TickScript {
        &self.script[self.tick.min(self.script.len() - 1)]
    }
}

impl World for ScriptedWorld {
    fn handle(&mut self, request: &WorldRequest) -> WorldResponse {
        match request {
            WorldRequest::GroundTruth => {
                self.tick += 1;
                let n = if self.now().at_goal {
                    self.goal_node
                } else {
                    self.node
                };
                let p = &self.plan.nodes[n];
                WorldResponse::GroundTruth {
                    pose: Some(Pose2 {
                        x_m: p.x_m,
                        y_m: p.y_m,
                        heading_rad: 0.0,
                        level: p.level,
                    }),
                    travelled_m: None,
                }
            }
            WorldRequest::Localize => {
                let p = &self.plan.nodes[self.node];
                WorldResponse::Localized {
                    odometry: Pose2 {
                        x_m: p.x_m,
                        y_m: p.y_m,
                        heading_rad: 0.0,
                        level: p.level,
                    },
                    location: match self.location {
                        Scripted::Node(_) => Location::Junction,
                        Scripted::Edge(edge) => Location::Corridor {
                            opening: edge as u64,
                            along_m: 1.0,
                        },
                        Scripted::Off => Location::OffRoute,
                    },
                    // This scripted world's handles are its edge indices: the core must
                    // treat them as opaque, and may only send them back.
                    openings: match self.location {
                        Scripted::Node(node) => self
                            .plan
                            .outgoing_walkable(node)
                            .into_iter()
                            .map(|edge| Opening {
                                handle: edge as u64,
                                bearing_deg: self.plan.edge_bearing_deg(edge),
                                width_m: 2.0,
                                level_change: 0,
                            })
                            .collect(),
                        _ => Vec::new(),
                    },
                }
            }
            WorldRequest::Sightings => {
                let signs = if self.now().sign_visible {
                    self.saw_sign_since_read = true;
                    // The board nearest the robot, so the trigger's locality rule admits it.
                    let here = &self.plan.nodes[self.node];
                    let s = self
                        .plan
                        .signs
                        .iter()
                        .min_by(|a, b| {
                            let da = (a.x_m - here.x_m).hypot(a.y_m - here.y_m);
                            let db = (b.x_m - here.x_m).hypot(b.y_m - here.y_m);
                            da.total_cmp(&db).then(a.id.cmp(&b.id))
                        })
                        .expect("the hospital has signs");
                    let f = s.facing_deg.to_radians();
                    vec![SignSighting {
                        track_id: s.id,
                        distance_m: 5.0,
                        view_angle_deg: 10.0,
                        plane: SignPlane {
                            centroid_m: [s.x_m, s.y_m, 2.2],
                            normal: [f.cos(), f.sin(), 0.0],
                            width_m: 1.2,
                            height_m: 0.6,
                        },
                    }]
                } else {
                    Vec::new()
                };
                WorldResponse::Sightings { signs }
            }
            WorldRequest::PlacePlates => {
                self.plates_said_goal = self.now().at_goal;
                let names = if self.plates_said_goal {
                    vec!["Tower B".to_string()]
                } else {
                    Vec::new()
                };
                WorldResponse::PlacePlates { names }
            }
            WorldRequest::Stop => {
                self.active = None;
                WorldResponse::Stopped
            }
            WorldRequest::ReadSign { track_id } => {
                self.saw_sign_since_read = false;
                let result = match self.now().parse {
                    0 => Ok(SignReading {
                        track_id: *track_id,
                        cues: vec![Cue::text("TOWER B", Direction::Left)],
                        errors: vec![],
                    }),
                    1 => Err("parser timed out".to_string()),
                    _ => Ok(SignReading {
                        track_id: *track_id,
                        cues: vec![Cue::text("#@!", Direction::Up)],
                        errors: vec!["garbage".into()],
                    }),
                };
                WorldResponse::Reading { result }
            }
            WorldRequest::Drive { command, .. } => {
                if let Some(active) = &self.active {
                    if active != command {
                        self.violations.push(format!(
                            "tick {}: {command:?} sent while {active:?} was active",
                            self.tick
                        ));
                    }
                }
                if matches!(command, MotionCommand::DriveToPose { .. }) && !self.saw_sign_since_read
                {
                    self.violations
                        .push(format!("tick {}: servo without a sign in view", self.tick));
                }
                let status = match command {
                    MotionCommand::TakeOpening { opening, .. } => {
                        let edge = &(*opening as usize);
                        if self.now().edge_blocked {
                            MotionStatus::Blocked {
                                reason: "scripted block".into(),
                            }
                        } else if *edge >= self.plan.edges.len()
                            || (self.plan.edge_start(*edge) != self.node
                                && self.location != Scripted::Edge(*edge))
                        {
                            MotionStatus::Blocked {
                                reason: "not at the edge's start".into(),
                            }
                        } else if self.tick % 3 == 0 && self.last_done_tick != self.tick {
                            self.last_done_tick = self.tick;
                            self.node = self.plan.edge_end(*edge);
                            self.location = Scripted::Node(self.node);
                            MotionStatus::Done { used_s: 0.05 }
                        } else {
                            self.location = Scripted::Edge(*edge);
                            MotionStatus::Running
                        }
                    }
                    MotionCommand::DriveToPose { .. } => {
                        self.location = Scripted::Off;
                        if self.now().servo_arrives {
                            MotionStatus::Done { used_s: 0.05 }
                        } else {
                            MotionStatus::Running
                        }
                    }
                    MotionCommand::RejoinNearest => {
                        self.location = Scripted::Node(self.node);
                        MotionStatus::Done { used_s: 0.05 }
                    }
                    // A look round: the turn ends where it started.
                    MotionCommand::Turn { .. } => MotionStatus::Done { used_s: 0.05 },
                };
                self.active = matches!(status, MotionStatus::Running).then(|| command.clone());
                WorldResponse::Motion { status }
            }
        }
    }
}

fn leaf() -> impl Strategy<Value = Behavior<Action>> {
    prop_oneof![
        8 => prop::sample::select(Action::ALL.to_vec()).prop_map(Behavior::Action),
        1 => (0.01f64..3.0).prop_map(Behavior::Wait),
        1 => Just(Behavior::WaitForever),
    ]
}

fn tree() -> impl Strategy<Value = Behavior<Action>> {
    leaf().prop_recursive(4, 40, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 1..4).prop_map(Behavior::Sequence),
            prop::collection::vec(inner.clone(), 1..4).prop_map(Behavior::Select),
            (inner.clone(), prop::collection::vec(inner.clone(), 1..3))
                .prop_map(|(c, b)| Behavior::While(Box::new(c), b)),
            inner.clone().prop_map(|c| Behavior::Invert(Box::new(c))),
            inner
                .clone()
                .prop_map(|c| Behavior::AlwaysSucceed(Box::new(c))),
            (0.01f64..5.0, inner.clone()).prop_map(|(t, c)| Behavior::Timeout(t, Box::new(c))),
            (inner.clone(), inner.clone(), inner.clone()).prop_map(|(c, s, f)| Behavior::If(
                Box::new(c),
                Box::new(s),
                Box::new(f)
            )),
            prop::collection::vec(inner.clone(), 1..3).prop_map(Behavior::WhenAny),
            prop::collection::vec(inner.clone(), 1..3).prop_map(Behavior::WhenAll),
            prop::collection::vec(inner, 1..3).prop_map(Behavior::Race),
        ]
    })
}

/// The tree with every time rounded to whole milliseconds.
fn whole_milliseconds(b: Behavior<Action>) -> Behavior<Action> {
    let ms = |t: f64| (t * 1000.0).round() / 1000.0;
    let all = |cs: Vec<Behavior<Action>>| cs.into_iter().map(whole_milliseconds).collect();
    let one = |c: Box<Behavior<Action>>| Box::new(whole_milliseconds(*c));
    match b {
        Behavior::Wait(t) => Behavior::Wait(ms(t)),
        Behavior::Timeout(t, c) => Behavior::Timeout(ms(t), one(c)),
        Behavior::Invert(c) => Behavior::Invert(one(c)),
        Behavior::AlwaysSucceed(c) => Behavior::AlwaysSucceed(one(c)),
        Behavior::If(c, s, f) => Behavior::If(one(c), one(s), one(f)),
        Behavior::While(c, body) => Behavior::While(one(c), all(body)),
        Behavior::WhileAll(c, body) => Behavior::WhileAll(one(c), all(body)),
        Behavior::Sequence(cs) => Behavior::Sequence(all(cs)),
        Behavior::MemorylessSequence(cs) => Behavior::MemorylessSequence(all(cs)),
        Behavior::Select(cs) => Behavior::Select(all(cs)),
        Behavior::MemorylessSelector(cs) => Behavior::MemorylessSelector(all(cs)),
        Behavior::WhenAll(cs) => Behavior::WhenAll(all(cs)),
        Behavior::WhenAny(cs) => Behavior::WhenAny(all(cs)),
        Behavior::After(cs) => Behavior::After(all(cs)),
        Behavior::Race(cs) => Behavior::Race(all(cs)),
        other => other,
    }
}

fn hospital() -> Arc<FloorPlan> {
    Arc::new(parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital").expect("fixture loads"))
}

struct Run {
    report: MissionReport,
    log: Vec<TickLogEntry>,
    violations: Vec<String>,
    plates_said_goal: bool,
    /// The robot ended on the goal's node.
    truly_at_goal: bool,
}

fn run(plan: &Arc<FloorPlan>, tree: &Behavior<Action>, script: &[TickScript]) -> Run {
    let start = plan.node_index(1).expect("node 1");
    let goal_node = plan.node_index(9).expect("node 9");
    let world = ScriptedWorld {
        plan: Arc::clone(plan),
        script: script.to_vec(),
        tick: 0,
        node: start,
        goal_node,
        location: Scripted::Node(start),
        active: None,
        saw_sign_since_read: false,
        last_done_tick: usize::MAX,
        violations: Vec::new(),
        plates_said_goal: false,
    };
    let mut config = MissionConfig::new("Tower B", start);
    config.strategy = NavStrategy::Signs;
    config.max_time_s = 12.0;
    config.tick_log = true;
    let mission = Mission::new(Arc::clone(plan), world, config).expect("mission");
    let (outcome, world) = mission.run_returning_world(tree);
    Run {
        report: outcome.report,
        log: outcome.tick_log,
        violations: world.violations,
        plates_said_goal: world.plates_said_goal,
        truly_at_goal: world.node == world.goal_node,
    }
}

/// Every action running after tick k-1 and not ticked in tick k is halted in tick k,
/// exactly once; when the run ends, everything still running is halted, exactly once.
fn check_halts(log: &[TickLogEntry], ticks: u64) -> Result<(), String> {
    use std::collections::BTreeMap;
    let mut by_tick: BTreeMap<u64, Vec<&TickLogEntry>> = BTreeMap::new();
    for e in log {
        by_tick.entry(e.tick).or_default().push(e);
    }
    let mut running: BTreeMap<u32, ()> = BTreeMap::new();
    for t in 1..=ticks {
        let entries = by_tick.remove(&t).unwrap_or_default();
        let ticked: BTreeMap<u32, Status> = entries
            .iter()
            .filter(|e| !e.halted)
            .map(|e| (e.node, e.status))
            .collect();
        let mut halts: Vec<u32> = entries
            .iter()
            .filter(|e| e.halted)
            .map(|e| e.node)
            .collect();
        halts.sort_unstable();
        let mut expected: Vec<u32> = running
            .keys()
            .copied()
            .filter(|n| !ticked.contains_key(n))
            .collect();
        let now_running: Vec<u32> = ticked
            .iter()
            .filter(|(_, s)| **s == Status::Running)
            .map(|(n, _)| *n)
            .collect();
        if t == ticks {
            expected.extend(now_running.iter().copied());
        }
        expected.sort_unstable();
        if halts != expected {
            return Err(format!("tick {t}: halted {halts:?}, expected {expected:?}"));
        }
        running = now_running.into_iter().map(|n| (n, ())).collect();
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_keep_the_mission_invariants(tree in tree(), script in prop::collection::vec(tick_script(), 1..150)) {
        prop_assume!(validate_tree(&tree).is_ok());
        let plan = hospital();
        let a = run(&plan, &tree, &script);
        prop_assert!(a.violations.is_empty(), "{:?}", a.violations);
        check_halts(&a.log, a.report.ticks).map_err(TestCaseError::fail)?;
        if a.report.success {
            // The world's last answer about where the robot is must have been the goal.
            // (Indexing the script by the report's tick count was off by one when the
            // arrival came in the same tick as another action finishing.)
            prop_assert!(a.plates_said_goal || a.truly_at_goal, "success away from the goal");
            prop_assert_eq!(a.report.stop_reason.as_str(), "arrived");
        }
        // Same script, same trace.
        let b = run(&plan, &tree, &script);
        prop_assert_eq!(&a.report, &b.report);
        prop_assert_eq!(&a.log, &b.log);
    }

    #[test]
    fn trees_round_trip_through_serde(tree in tree()) {
        let json = serde_json::to_string(&tree).unwrap();
        match validate_tree(&tree) {
            Ok(()) => prop_assert_eq!(parse_tree(&json, "t").unwrap(), tree),
            Err(_) => prop_assert!(parse_tree(&json, "t").is_err()),
        }
    }

    #[test]
    fn trees_round_trip_through_btcpp_xml(tree in tree()) {
        // BT.CPP's time ports are whole milliseconds.
        let tree = whole_milliseconds(tree);
        let xml = signnav::tree_xml::to_btcpp_xml(&tree);
        match validate_tree(&tree) {
            Ok(()) => prop_assert_eq!(signnav::tree_xml::parse_btcpp_xml(&xml, "t").unwrap(), tree),
            Err(_) => prop_assert!(signnav::tree_xml::parse_btcpp_xml(&xml, "t").is_err()),
        }
    }

    #[test]
    fn btcpp_xml_reading_never_panics(
        tree in tree(),
        cut in 0usize..4000,
        flips in prop::collection::vec((0usize..4000, any::<u8>()), 0..6),
        junk in ".{0,200}",
    ) {
        let mut bytes = signnav::tree_xml::to_btcpp_xml(&tree).into_bytes();
        for (at, b) in flips {
            let n = bytes.len();
            bytes[at % n] = b;
        }
        bytes.truncate(cut.max(1).min(bytes.len()));
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let _ = signnav::tree_xml::parse_btcpp_xml(&text, "t");
        let _ = signnav::tree_xml::parse_btcpp_xml(&junk, "t");
    }

    #[test]
    fn a_finished_tree_returns_none(tree in tree(), outcomes in prop::collection::vec(0u8..3, 1..50)) {
        prop_assume!(validate_tree(&tree).is_ok());
        struct Scripted(Vec<u8>, usize, usize);
        impl ActionExecutor for Scripted {
            fn tick_action(&mut self, _: Action, dt_s: f64) -> (Status, f64) {
                self.1 += 1;
                match self.0[self.1 % self.0.len()] { 0 => (Status::Success, dt_s), 1 => (Status::Failure, dt_s), _ => (Status::Running, 0.0) }
            }
            fn halt_action(&mut self, _: Action) { self.2 += 1; }
        }
        let mut exec = Scripted(outcomes, 0, 0);
        let mut runner = TreeRunner::new(&tree, false);
        let mut finished = false;
        for _ in 0..200 {
            match runner.tick(&mut exec, 0.1) {
                None => { prop_assert!(finished, "None before the tree finished"); }
                Some(Status::Running) => prop_assert!(!finished),
                Some(_) => { prop_assert!(!finished, "finished twice"); finished = true; prop_assert!(runner.running().is_empty()); }
            }
        }
    }
}

#[test]
fn default_tree_preempts_motion_for_a_sign_and_halts_it() {
    let plan = hospital();
    let tree = signnav::bt::default_tree();
    let mut script: Vec<TickScript> = (0..200)
        .map(|_| TickScript {
            sign_visible: false,
            parse: 0,
            servo_arrives: true,
            edge_blocked: false,
            at_goal: false,
        })
        .collect();
    // While the robot drives its first corridor (a sure belief arrives at the goal's
    // node after a look round a few ticks later); the servo takes its time, so the tick
    // that sees the board does not come back to FollowGoal.
    script[4].sign_visible = true;
    script[5].sign_visible = true;
    for tick in &mut script[4..8] {
        tick.servo_arrives = false;
    }
    let r = run(&plan, &tree, &script);
    assert!(r.violations.is_empty(), "{:?}", r.violations);
    let trace: Vec<String> = r
        .log
        .iter()
        .take(60)
        .map(|e| format!("{} {:?} {:?} {}", e.tick, e.action, e.status, e.halted))
        .collect();
    assert!(
        r.log
            .iter()
            .any(|e| e.halted && e.action == Action::FollowGoal),
        "FollowGoal was never halted: {trace:#?} {:?}",
        r.report.events
    );
    assert!(r
        .report
        .events
        .iter()
        .any(|e| e.kind == signnav::mission::report::EventKind::SignRead));
    check_halts(&r.log, r.report.ticks).unwrap();
}
