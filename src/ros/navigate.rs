//! Nav2's `NavigateToPose` action (Jazzy layout): the messages, the server the simulated
//! robot runs, and a client. The simulated robot takes goals in `odom`, and in `map`
//! (the floor plan's frame, which it knows from its start pose). A cancelled goal stops
//! the robot.

use super::msgs::{Header, Pose, PoseStamped, Quaternion, Vector3};
use super::RosError;
use crate::geometry::{self, Map, Odom, Transform};
use ros2_client::action::{
    ActionClientQosPolicies, ActionServerQosPolicies, AsyncActionServer, GoalEndStatus,
};
use ros2_client::qos::{Durability, History};
use ros2_client::{ActionTypeName, Name, Node, QosProfile, ServiceMapping};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// builtin_interfaces/Duration
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RosDuration {
    pub sec: i32,
    pub nanosec: u32,
}

impl RosDuration {
    fn from_secs_f64(s: f64) -> Self {
        let t = super::msgs::Time::from_secs_f64(s.max(0.0));
        RosDuration {
            sec: t.sec,
            nanosec: t.nanosec,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseGoal {
    pub pose: PoseStamped,
    pub behavior_tree: String,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseResult {
    pub error_code: u16,
    pub error_msg: String,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseFeedback {
    pub current_pose: PoseStamped,
    pub navigation_time: RosDuration,
    pub estimated_time_remaining: RosDuration,
    pub number_of_recoveries: i16,
    pub distance_remaining: f32,
}

impl ros2_client::Message for NavigateToPoseGoal {}
impl ros2_client::Message for NavigateToPoseResult {}
impl ros2_client::Message for NavigateToPoseFeedback {}

fn service_qos() -> QosProfile {
    QosProfile::publisher_default()
        .history(History::KeepLast { depth: 10 })
        .durability(Durability::Volatile)
}

fn action_name(name: &str) -> Result<Name, RosError> {
    Name::parse(name).map_err(|e| RosError::Dds(format!("action {name:?}: {e:?}")))
}

fn action_type() -> ActionTypeName {
    ActionTypeName::new("nav2_msgs", "NavigateToPose")
}

/// What the server and the robot's control loop share.
#[derive(Clone, Debug, Default)]
pub struct NavState {
    /// The goal being driven to, `[x, y, yaw]` in the odom frame.
    pub target: Option<[f64; 3]>,
    /// Where the odom frame sits in the map frame, when the robot knows (the simulated
    /// robot does): goals in `map` are accepted then.
    pub map_from_odom: Option<Transform<Map, Odom>>,
    pub goals_rejected: u64,
    /// The robot's pose in the odom frame, `[x, y, yaw]`.
    pub odom_pose: [f64; 3],
    pub reached: bool,
    pub goals_received: u64,
    pub goals_succeeded: u64,
    pub goals_canceled: u64,
}

/// Runs a `NavigateToPose` server on its own thread until the process ends.
pub fn spawn_server(
    node: &mut Node,
    name: &str,
    state: Arc<Mutex<NavState>>,
) -> Result<(), RosError> {
    let status_qos = QosProfile::publisher_default()
        .history(History::KeepLast { depth: 1 })
        .durability(Durability::TransientLocal);
    let server = node
        .create_action_server::<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>(
            ServiceMapping::Enhanced,
            &action_name(name)?,
            &action_type(),
            ActionServerQosPolicies {
                goal_service: service_qos(),
                result_service: service_qos(),
                cancel_service: service_qos(),
                feedback_publisher: QosProfile::publisher_default(),
                status_publisher: status_qos,
            },
        )
        .map_err(|e| RosError::Dds(e.to_string()))?;
    let server = AsyncActionServer::new(server);
    std::thread::Builder::new()
        .name("navigate-to-pose".into())
        .spawn(move || {
            let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            else {
                return;
            };
            runtime.block_on(serve(server, state));
        })
        .map_err(|e| RosError::Dds(format!("cannot start the action server thread: {e}")))?;
    Ok(())
}

pub(crate) fn lock(state: &Mutex<NavState>) -> std::sync::MutexGuard<'_, NavState> {
    match state.lock() {
        Ok(s) => s,
        Err(poisoned) => poisoned.into_inner(),
    }
}

async fn serve(
    server: AsyncActionServer<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>,
    state: Arc<Mutex<NavState>>,
) {
    loop {
        let handle = match server.receive_new_goal().await {
            Ok(h) => h,
            Err(e) => {
                tracing::warn!("NavigateToPose: receiving a goal failed: {e:?}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let Some(goal) = server.get_new_goal(handle.clone()) else {
            continue;
        };
        let p = &goal.pose.pose;
        let given = [p.position.x, p.position.y, p.orientation.yaw_rad()];
        let map_from_odom = lock(&state).map_from_odom;
        // Goals in odom as they are; in map only where the robot knows its map pose; an
        // empty frame id means odom, as for Nav2's global frame default here.
        let target = match (goal.pose.header.frame_id.as_str(), map_from_odom) {
            ("odom" | "", _) => Some(given),
            ("map", Some(map_from_odom)) => {
                let p = map_from_odom.inverse()
                    * geometry::Pose::<Map>::new(given[0], given[1], given[2]);
                Some([p.x_m(), p.y_m(), p.heading_rad()])
            }
            _ => None,
        };
        let Some(target) = target.filter(|t| t.iter().all(|v| v.is_finite())) else {
            tracing::warn!(
                "NavigateToPose: rejected a goal in frame {:?}",
                goal.pose.header.frame_id
            );
            lock(&state).goals_rejected += 1;
            let _ = server.reject_goal(handle).await;
            continue;
        };
        let Ok(accepted) = server.accept_goal(handle).await else {
            continue;
        };
        let Ok(executing) = server.start_executing_goal(accepted).await else {
            continue;
        };
        {
            let mut s = lock(&state);
            s.goals_received += 1;
            s.target = Some(target);
            s.reached = false;
        }
        let started = Instant::now();
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        let end = loop {
            tokio::select! {
                _ = tick.tick() => {
                    let (pose, reached) = {
                        let s = lock(&state);
                        (s.odom_pose, s.reached)
                    };
                    if reached {
                        break GoalEndStatus::Succeeded;
                    }
                    let remaining = (target[0] - pose[0]).hypot(target[1] - pose[1]);
                    let feedback = NavigateToPoseFeedback {
                        current_pose: PoseStamped {
                            header: Header { stamp: super::msgs::wall_stamp(), frame_id: "odom".into() },
                            pose: Pose {
                                position: Vector3 { x: pose[0], y: pose[1], z: 0.0 },
                                orientation: Quaternion::from_yaw(pose[2]),
                            },
                        },
                        navigation_time: RosDuration::from_secs_f64(started.elapsed().as_secs_f64()),
                        estimated_time_remaining: RosDuration::from_secs_f64(remaining),
                        number_of_recoveries: 0,
                        distance_remaining: remaining as f32,
                    };
                    let _ = server.publish_feedback(executing.clone(), feedback).await;
                }
                cancel = server.receive_cancel_request() => {
                    let Ok(cancel) = cancel else { continue };
                    let mine = executing.goal_id();
                    if cancel.contains_goal(&mine) {
                        let _ = server.respond_to_cancel_requests(&cancel, std::iter::once(mine)).await;
                        break GoalEndStatus::Canceled;
                    }
                }
            }
        };
        {
            let mut s = lock(&state);
            s.target = None;
            match end {
                GoalEndStatus::Succeeded => s.goals_succeeded += 1,
                GoalEndStatus::Canceled => s.goals_canceled += 1,
                GoalEndStatus::Aborted => {}
            }
        }
        let result = NavigateToPoseResult {
            error_code: 0,
            error_msg: String::new(),
        };
        let _ = tokio::time::timeout(
            Duration::from_secs(5),
            server.send_result_response(executing, end, result),
        )
        .await;
    }
}

/// A `NavigateToPose` action client.
pub type NavigateClient = ros2_client::action::ActionClient<
    NavigateToPoseGoal,
    NavigateToPoseResult,
    NavigateToPoseFeedback,
>;

/// A `NavigateToPose` client for the action `name` (e.g. `/navigate_to_pose`).
pub fn create_client(node: &mut Node, name: &str) -> Result<NavigateClient, RosError> {
    node.create_action_client::<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>(
        ServiceMapping::Enhanced,
        &action_name(name)?,
        &action_type(),
        ActionClientQosPolicies {
            goal_service: service_qos(),
            result_service: service_qos(),
            cancel_service: service_qos(),
            feedback_subscription: QosProfile::publisher_default(),
            status_subscription: QosProfile::publisher_default()
                .history(History::KeepLast { depth: 1 })
                .durability(Durability::TransientLocal),
        },
    )
    .map_err(|e| RosError::Dds(e.to_string()))
}

/// A goal at `[x, y, yaw]` (metres, radians) in `frame_id` (`odom` or `map`).
pub fn goal_message(target: [f64; 3], frame_id: &str) -> NavigateToPoseGoal {
    NavigateToPoseGoal {
        pose: PoseStamped {
            header: Header {
                stamp: super::msgs::wall_stamp(),
                frame_id: frame_id.into(),
            },
            pose: Pose {
                position: Vector3 {
                    x: target[0],
                    y: target[1],
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(target[2]),
            },
        },
        behavior_tree: String::new(),
    }
}

/// How a goal ended, for the client.
#[derive(Clone, Debug, Serialize)]
pub struct GoalOutcome {
    pub accepted: bool,
    /// action_msgs/GoalStatus: 4 succeeded, 5 canceled, 6 aborted; 0 when unknown.
    pub status: i8,
    pub status_name: String,
    pub canceled_by_us: bool,
    pub feedback_messages: u64,
    pub last_distance_remaining_m: Option<f32>,
    pub wall_s: f64,
}

/// Sends a goal and waits for its result (all waits bounded by `timeout`); cancels it
/// after `cancel_after` if given, as a halted tree action does.
pub fn send_goal_and_wait(
    node: &mut Node,
    name: &str,
    target: [f64; 3],
    frame_id: &str,
    cancel_after: Option<Duration>,
    timeout: Duration,
) -> Result<GoalOutcome, RosError> {
    let client = create_client(node, name)?;
    let goal = goal_message(target, frame_id);
    let started = Instant::now();
    let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    else {
        return Err(RosError::Dds("cannot start the async runtime".into()));
    };
    runtime.block_on(async {
        let left = || timeout.saturating_sub(started.elapsed());
        // The server may still be being discovered: retry the goal until accepted or timeout.
        let (goal_id, response) = loop {
            match tokio::time::timeout(
                Duration::from_secs(2).min(left()),
                client.async_send_goal(goal.clone()),
            )
            .await
            {
                Ok(Ok(r)) => break r,
                _ if left().is_zero() => {
                    return Err(RosError::Dds("no NavigateToPose server answered".into()))
                }
                _ => continue,
            }
        };
        let mut outcome = GoalOutcome {
            accepted: response.accepted,
            status: 0,
            status_name: "unknown".into(),
            canceled_by_us: false,
            feedback_messages: 0,
            last_distance_remaining_m: None,
            wall_s: 0.0,
        };
        if !response.accepted {
            outcome.status_name = "rejected".into();
            return Ok(outcome);
        }
        let result = client.async_request_result(goal_id);
        tokio::pin!(result);
        let cancel_at = cancel_after.map(|d| Instant::now() + d);
        let mut poll = tokio::time::interval(Duration::from_millis(20));
        loop {
            tokio::select! {
                r = &mut result => {
                    match r {
                        Ok((status, _)) => {
                            outcome.status = status as i8;
                            outcome.status_name = format!("{status:?}").to_lowercase();
                        }
                        Err(e) => outcome.status_name = format!("error: {e:?}"),
                    }
                    break;
                }
                _ = poll.tick() => {
                    while let Ok(Some(f)) = client.receive_feedback(goal_id) {
                        outcome.feedback_messages += 1;
                        outcome.last_distance_remaining_m = Some(f.distance_remaining);
                    }
                    if cancel_at.is_some_and(|t| Instant::now() >= t) && !outcome.canceled_by_us {
                        outcome.canceled_by_us = true;
                        let _ = client.cancel_goal(goal_id);
                    }
                    if left().is_zero() {
                        outcome.status_name = "timeout".into();
                        break;
                    }
                }
            }
        }
        outcome.wall_s = started.elapsed().as_secs_f64();
        Ok(outcome)
    })
}
