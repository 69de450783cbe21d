//! What the robot tells the ROS graph: twists, goals, signs read, and the publishers
//! of mission events and the belief's pose.

use super::RosWorld;
use crate::ros::msgs::*;
use crate::ros::{topic, RosError};
use crate::world::SignReading;
use ros2_client::{Publisher, QosProfile};

impl RosWorld {
    /// A publisher of mission events as JSON on `std_msgs/String`.
    pub fn event_publisher(&mut self) -> Result<Publisher<String>, RosError> {
        let t = topic(
            &self.node,
            &self.settings.events_topic,
            "std_msgs",
            "String",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<String>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }

    /// A publisher of the belief's best pose (map frame).
    pub fn belief_publisher(&mut self) -> Result<Publisher<PoseStamped>, RosError> {
        let t = topic(
            &self.node,
            &self.settings.belief_topic,
            "geometry_msgs",
            "PoseStamped",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<PoseStamped>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }

    pub(super) fn send_twist(&mut self, linear_mps: f64, angular_radps: f64) {
        let mut t = Twist::default();
        t.linear.x = linear_mps;
        t.angular.z = angular_radps;
        if self.twist_out.publish(t).is_ok() {
            self.stats.twists_sent += 1;
        }
    }

    /// Publishes a goal (`[x, y, yaw]`, odometry frame) for anyone watching.
    pub(super) fn publish_goal(&mut self, goal: [f64; 3]) {
        self.stats.goals_published += 1;
        let _ = self.goal_out.publish(PoseStamped {
            header: Header {
                stamp: crate::ros::msgs::wall_stamp(),
                frame_id: "odom".into(),
            },
            pose: Pose {
                position: Vector3 {
                    x: goal[0],
                    y: goal[1],
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(goal[2]),
            },
        });
    }

    pub(super) fn publish_reading(&mut self, reading: &SignReading) {
        let header = Header {
            stamp: crate::ros::msgs::wall_stamp(),
            frame_id: "odom".into(),
        };
        let plane = self
            .sightings
            .iter()
            .find(|s| s.track_id == reading.track_id)
            .map(|s| s.plane.clone());
        let json = serde_json::json!({
            "stamp": header.stamp.as_secs_f64(),
            "sign_id": reading.track_id,
            "cues": reading.cues,
            "errors": reading.errors,
            "plane_odom": plane,
            "robot_odom": self.odometry,
        });
        let sign = Sign::from_reading(reading, &[], header);
        let ok = self.sign_out.publish(sign).is_ok();
        let ok_json = self.sign_json_out.publish(json.to_string()).is_ok();
        if ok && ok_json {
            self.stats.signs_published += 1;
        }
    }
}

/// Where `ros mission` shows itself live: markers (floor plan, boards read and what they
/// said, the belief's best pose) and the way being driven.
pub const MARKERS_TOPIC: &str = "/signnav/markers";
pub const PATH_TOPIC: &str = "/signnav/path";

impl RosWorld {
    /// A publisher of `visualization_msgs/MarkerArray` on [`MARKERS_TOPIC`].
    pub fn markers_publisher(&mut self) -> Result<Publisher<MarkerArray>, RosError> {
        let t = topic(
            &self.node,
            MARKERS_TOPIC,
            "visualization_msgs",
            "MarkerArray",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<MarkerArray>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }

    /// A publisher of `nav_msgs/Path` on [`PATH_TOPIC`].
    pub fn path_publisher(&mut self) -> Result<Publisher<Path>, RosError> {
        let t = topic(
            &self.node,
            PATH_TOPIC,
            "nav_msgs",
            "Path",
            &QosProfile::publisher_default(),
        )?;
        self.node
            .create_publisher::<Path>(&t, None)
            .map_err(|e| RosError::Dds(e.to_string()))
    }
}
