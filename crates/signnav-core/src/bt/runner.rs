//! Ticks a bonsai-bt tree and adds what bonsai-bt lacks: every action that was running
//! and is abandoned (by a Timeout, a While or Race ending, a pre-empting branch, or the
//! tree finishing) is halted exactly once, so its motion is cancelled.
//!
//! bonsai-bt only hands the callback an `&Action`, so to tell two uses of the same action
//! apart the runner numbers every action node (preorder) before building the tree.
//! An abandoned action is halted at the end of the first tick that does not tick it
//! again; when the tree finishes, everything still running is halted at once.

use super::{Action, Behavior, Status};
use bonsai_bt::{Event, UpdateArgs, BT, RUNNING};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Above this many action calls in one tick the tree is looping without consuming time
/// (e.g. a While whose body always succeeds instantly): the runner stops it.
pub const MAX_ACTION_CALLS_PER_TICK: usize = 10_000;

/// What the tree's actions do: implemented by the mission, and by scripted worlds in tests.
pub trait ActionExecutor {
    /// Runs one action for at most `dt_s` seconds; returns its status and the time left.
    fn tick_action(&mut self, action: Action, dt_s: f64) -> (Status, f64);
    /// The action was running and the tree abandoned it: cancel what it started.
    fn halt_action(&mut self, action: Action);
}

/// One line of `--tick-log`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickLogEntry {
    pub tick: u64,
    /// Simulated (or robot) time when the tick began, seconds.
    pub t_s: f64,
    /// Number of the action node, counting actions in preorder: `tree show` labels each
    /// action `#n` with it.
    pub node: u32,
    pub action: Action,
    /// `success`, `failure`, `running`, or for halts the status it had (`running`).
    pub status: Status,
    pub halted: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
struct NodeAction {
    node: u32,
    action: Action,
}

pub struct TreeRunner {
    bt: BT<NodeAction, ()>,
    /// The action of each numbered node.
    node_actions: Vec<Action>,
    running: BTreeMap<u32, Action>,
    tick: u64,
    /// Time ticked so far (the sum of `dt_s`), seconds.
    elapsed_s: f64,
    log: Option<Vec<TickLogEntry>>,
    livelocked: bool,
    finished: Option<Status>,
}

impl TreeRunner {
    /// Builds a runner; the tree must have passed [`super::validate_tree`].
    pub fn new(tree: &Behavior<Action>, keep_log: bool) -> TreeRunner {
        let mut node_actions = Vec::new();
        let numbered = number(tree, &mut node_actions);
        TreeRunner {
            bt: BT::new(numbered, ()),
            node_actions,
            running: BTreeMap::new(),
            tick: 0,
            elapsed_s: 0.0,
            log: keep_log.then(Vec::new),
            livelocked: false,
            finished: None,
        }
    }

    /// Ticks once. `None` once the tree has finished (bonsai-bt's contract).
    pub fn tick<E: ActionExecutor>(&mut self, executor: &mut E, dt_s: f64) -> Option<Status> {
        if self.finished.is_some() {
            return None;
        }
        self.tick += 1;
        let tick = self.tick;
        let started_s = (self.elapsed_s * 1000.0).round() / 1000.0;
        self.elapsed_s += dt_s.max(0.0);
        let mut ticked: BTreeMap<u32, Status> = BTreeMap::new();
        let mut calls = 0usize;
        let mut livelocked = false;
        let log = &mut self.log;
        let event: Event = UpdateArgs { dt: dt_s }.into();
        let result = self.bt.tick(
            &event,
            &mut |args: bonsai_bt::ActionArgs<Event, NodeAction>, _: &mut ()| {
                calls += 1;
                if calls > MAX_ACTION_CALLS_PER_TICK {
                    // Running unwinds every composite without looping again.
                    livelocked = true;
                    return RUNNING;
                }
                let NodeAction { node, action } = *args.action;
                let (status, left) = executor.tick_action(action, args.dt);
                ticked.insert(node, status);
                if let Some(log) = log.as_mut() {
                    log.push(TickLogEntry {
                        tick,
                        t_s: started_s,
                        node,
                        action,
                        status,
                        halted: false,
                    });
                }
                (status, left.clamp(0.0, args.dt))
            },
        );
        self.livelocked |= livelocked;
        let status = result.map(|(s, _)| s);
        // Halt what ran last tick and was not ticked now.
        let previous = std::mem::take(&mut self.running);
        for (node, action) in previous {
            if !ticked.contains_key(&node) {
                self.halt(node, action, executor);
            }
        }
        let now_running: BTreeMap<u32, Action> = ticked
            .iter()
            .filter(|(_, s)| **s == Status::Running)
            .filter_map(|(n, _)| self.action_of(*n).map(|a| (*n, a)))
            .collect();
        self.running = now_running;
        if let Some(s @ (Status::Success | Status::Failure)) = status {
            self.finished = Some(s);
            self.halt_all(executor);
        }
        status
    }

    /// Halts everything still running (mission timeout, shutdown), each exactly once.
    pub fn halt_all<E: ActionExecutor>(&mut self, executor: &mut E) {
        let running = std::mem::take(&mut self.running);
        for (node, action) in running {
            self.halt(node, action, executor);
        }
    }

    fn halt<E: ActionExecutor>(&mut self, node: u32, action: Action, executor: &mut E) {
        executor.halt_action(action);
        if let Some(log) = self.log.as_mut() {
            log.push(TickLogEntry {
                tick: self.tick,
                t_s: (self.elapsed_s * 1000.0).round() / 1000.0,
                node,
                action,
                status: Status::Running,
                halted: true,
            });
        }
    }

    fn action_of(&self, node: u32) -> Option<Action> {
        self.node_actions.get(node as usize).copied()
    }

    pub fn ticks(&self) -> u64 {
        self.tick
    }

    pub fn finished(&self) -> Option<Status> {
        self.finished
    }

    /// Whether a tick ever exceeded [`MAX_ACTION_CALLS_PER_TICK`].
    pub fn livelocked(&self) -> bool {
        self.livelocked
    }

    /// Actions running after the last tick, by node.
    pub fn running(&self) -> &BTreeMap<u32, Action> {
        &self.running
    }

    pub fn take_log(&mut self) -> Vec<TickLogEntry> {
        self.log.as_mut().map(std::mem::take).unwrap_or_default()
    }
}

fn number(b: &Behavior<Action>, next: &mut Vec<Action>) -> Behavior<NodeAction> {
    let many = |cs: &[Behavior<Action>], next: &mut Vec<Action>| {
        cs.iter().map(|c| number(c, next)).collect::<Vec<_>>()
    };
    match b {
        Behavior::Action(a) => {
            let node = next.len() as u32;
            next.push(*a);
            Behavior::Action(NodeAction { node, action: *a })
        }
        Behavior::Wait(t) => Behavior::Wait(*t),
        Behavior::WaitForever => Behavior::WaitForever,
        Behavior::Invert(c) => Behavior::Invert(Box::new(number(c, next))),
        Behavior::AlwaysSucceed(c) => Behavior::AlwaysSucceed(Box::new(number(c, next))),
        Behavior::Timeout(t, c) => Behavior::Timeout(*t, Box::new(number(c, next))),
        Behavior::If(c, s, f) => {
            let c = number(c, next);
            let s = number(s, next);
            Behavior::If(Box::new(c), Box::new(s), Box::new(number(f, next)))
        }
        Behavior::While(c, body) => {
            let c = number(c, next);
            Behavior::While(Box::new(c), many(body, next))
        }
        Behavior::WhileAll(c, body) => {
            let c = number(c, next);
            Behavior::WhileAll(Box::new(c), many(body, next))
        }
        Behavior::Sequence(cs) => Behavior::Sequence(many(cs, next)),
        Behavior::MemorylessSequence(cs) => Behavior::MemorylessSequence(many(cs, next)),
        Behavior::Select(cs) => Behavior::Select(many(cs, next)),
        Behavior::MemorylessSelector(cs) => Behavior::MemorylessSelector(many(cs, next)),
        Behavior::WhenAll(cs) => Behavior::WhenAll(many(cs, next)),
        Behavior::WhenAny(cs) => Behavior::WhenAny(many(cs, next)),
        Behavior::After(cs) => Behavior::After(many(cs, next)),
        Behavior::Race(cs) => Behavior::Race(many(cs, next)),
    }
}
