//! The ROS 2 message layouts (`crate::ros_msgs`) as messages RustDDS can carry.

pub use crate::ros_msgs::*;

macro_rules! messages {
    ($($t:ty),*) => { $(impl ros2_client::Message for $t {})* };
}

messages!(
    Image,
    CameraInfo,
    PoseStamped,
    Odometry,
    Twist,
    Sign,
    LaserScan,
    MarkerArray,
    Path
);
