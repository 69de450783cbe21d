//! `ros mission` shown live over DDS, for RViz and Foxglove as the mission runs: the
//! floor plan, the boards read with what they said, the belief's mass on every node and its
//! best pose as markers
//! on `/signnav/markers` (the floor plan again every 10 s, for a viewer that joins late),
//! the way being driven as a `nav_msgs/Path` on `/signnav/path`, the belief's pose on its
//! topic. The messages are the ones `--mcap` writes (`signnav::mcap_run::RunView`), stamped
//! with the wall clock as the robot's own topics are.

use signnav::mcap_run::{
    McapOptions, Out, RunMessage, RunView, BELIEF, BELIEF_MASS, BOARDS, FLOOR_PLAN, GOAL,
};
use signnav::mission::Mission;
use signnav::ros::msgs::{
    wall_stamp, ColorRgba, Header, Marker, MarkerArray, Path, PoseStamped, Vector3,
};
use signnav::ros::robot_world::RosWorld;
use std::sync::{Arc, Mutex};

/// The floor plan is published again after this much mission time.
const PLAN_AGAIN_S: f64 = 10.0;

pub(crate) struct LiveView {
    view: RunView,
    markers: ros2_client::Publisher<MarkerArray>,
    path: ros2_client::Publisher<Path>,
    beliefs: ros2_client::Publisher<PoseStamped>,
    plan_shown_s: Option<f64>,
}

impl LiveView {
    pub(crate) fn new(
        world: &mut RosWorld,
        plan: Arc<signnav::floorplan::FloorPlan>,
        dt_s: f64,
    ) -> anyhow::Result<LiveView> {
        let options = McapOptions {
            scan_every_ticks: 0,
            image_every_frames: 0,
        };
        Ok(LiveView {
            view: RunView::new(plan, dt_s, options),
            markers: world.markers_publisher()?,
            path: world.path_publisher()?,
            beliefs: world.belief_publisher()?,
            plan_shown_s: None,
        })
    }

    fn plan_if_due(&mut self, t_s: f64) {
        if self.plan_shown_s.is_none_or(|s| t_s - s >= PLAN_AGAIN_S) {
            self.plan_shown_s = Some(t_s);
            let plan = self.view.floor_plan(t_s);
            self.publish(vec![plan], None);
        }
    }

    /// Publishes what the view shows live; `probability` labels the belief's pose.
    fn publish(&mut self, shown: Vec<Out>, probability: Option<f64>) {
        for o in shown {
            match (o.topic, o.message) {
                (FLOOR_PLAN | BOARDS | BELIEF_MASS, RunMessage::Markers(mut array)) => {
                    // One topic holds every namespace: no DELETEALL across them.
                    array.markers.retain(|m| m.action != Marker::DELETEALL);
                    for m in &mut array.markers {
                        m.header.stamp = wall_stamp();
                    }
                    let _ = self.markers.publish(array);
                }
                (GOAL, RunMessage::Pose(goal)) => {
                    let Some(here) = self.view.odometry() else {
                        continue;
                    };
                    let header = Header {
                        stamp: wall_stamp(),
                        frame_id: "odom".into(),
                    };
                    let mut start = goal.clone();
                    start.pose.position = Vector3 {
                        x: here.x_m,
                        y: here.y_m,
                        z: goal.pose.position.z,
                    };
                    start.pose.orientation =
                        signnav::ros::msgs::Quaternion::from_yaw(here.heading_rad);
                    let mut poses = vec![start, goal];
                    for p in &mut poses {
                        p.header = header.clone();
                    }
                    let _ = self.path.publish(Path { header, poses });
                }
                (BELIEF, RunMessage::Pose(mut pose)) => {
                    pose.header.stamp = wall_stamp();
                    let _ = self.markers.publish(belief_markers(&pose, probability));
                    let _ = self.beliefs.publish(pose);
                }
                _ => {}
            }
        }
    }
}

/// The belief's best pose as an arrow with its probability above it (map frame).
fn belief_markers(pose: &PoseStamped, probability: Option<f64>) -> MarkerArray {
    let colour = ColorRgba::rgba(0.2, 0.8, 1.0, 0.9);
    let mut arrow = Marker {
        header: pose.header.clone(),
        ns: "belief".into(),
        r#type: Marker::ARROW,
        pose: pose.pose,
        scale: Vector3 {
            x: 1.5,
            y: 0.3,
            z: 0.3,
        },
        color: colour,
        ..Default::default()
    };
    let mut text = arrow.clone();
    text.ns = "belief_text".into();
    text.r#type = Marker::TEXT_VIEW_FACING;
    text.pose.position.z += 1.5;
    text.scale.z = 0.5;
    text.text = match probability {
        Some(p) => format!("belief p {p:.2}"),
        None => "belief".into(),
    };
    arrow.id = 0;
    MarkerArray {
        markers: vec![arrow, text],
    }
}

/// Feeds `live` from the mission's world calls and belief samples.
pub(crate) fn attach<W: signnav::world::World>(
    mission: &mut Mission<W>,
    live: LiveView,
    dt_s: f64,
) {
    let live = Arc::new(Mutex::new(live));
    {
        let live = Arc::clone(&live);
        mission.on_record(move |call| {
            let Ok(mut live) = live.lock() else { return };
            live.plan_if_due(call.tick as f64 * dt_s);
            let shown = live.view.call(call);
            live.publish(shown, None);
        });
    }
    {
        let live = Arc::clone(&live);
        mission.on_belief(move |sample| {
            let Ok(mut live) = live.lock() else { return };
            let shown = live.view.belief(sample);
            live.publish(shown, Some(sample.probability));
        });
    }
    mission.on_belief_mass(move |snapshot| {
        let Ok(mut live) = live.lock() else { return };
        let shown = live.view.belief_mass(snapshot);
        live.publish(shown, None);
    });
}
