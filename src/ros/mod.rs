//! The ROS 2 bridge (cargo feature `ros`): ros2-client over RustDDS, no ROS installation.
//! Topics carry REP 103/105 frames and units (map, odom, base_link; metres, radians).
//!
//! Network safety: DDS discovery multicasts out of every interface with the MULTICAST
//! flag. `RosOptions::localhost_only` restricts the participant to 127.0.0.1, which tests
//! always set (and run inside a private network namespace with only loopback up).

pub(crate) mod fire_door;
pub(crate) mod levels;
pub mod msgs;
pub mod navigate;
pub mod robot_world;
pub mod sim_robot;
pub mod watch;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};

#[derive(Debug, thiserror::Error)]
pub enum RosError {
    #[error("ROS_DOMAIN_ID must be 0..=232, got {0:?}")]
    DomainId(String),
    #[error("DDS: {0}")]
    Dds(String),
    #[error("{0}")]
    Setup(String),
}

/// Where and how to join the ROS graph.
#[derive(Clone, Debug, PartialEq)]
pub struct RosOptions {
    pub domain_id: u16,
    /// Only 127.0.0.1: nothing leaves the machine.
    pub localhost_only: bool,
    /// Reliable delivery for sensor topics instead of best-effort sensor-data QoS.
    pub reliable_sensors: bool,
}

impl RosOptions {
    /// `ROS_DOMAIN_ID` from the environment (0 when unset), as ROS tools do; ros2-client
    /// itself would always use 0.
    pub fn from_env(localhost_only: bool) -> Result<RosOptions, RosError> {
        let domain_id = match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(RosError::DomainId(v))?,
            _ => 0,
        };
        Ok(RosOptions {
            domain_id,
            localhost_only,
            reliable_sensors: false,
        })
    }

    pub fn context(&self) -> Result<Context, RosError> {
        let mut builder = DomainParticipantBuilder::new(self.domain_id);
        if self.localhost_only {
            builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
        }
        let participant = builder.build().map_err(|e| RosError::Dds(e.to_string()))?;
        Context::from_domain_participant(participant).map_err(|e| RosError::Dds(e.to_string()))
    }

    /// Sensor-data QoS (best effort, keep last 5), or reliable keep-last 30.
    pub fn sensor_qos(&self) -> QosProfile {
        use ros2_client::qos::{History, WhenFull};
        if self.reliable_sensors {
            QosProfile::publisher_default()
                .reliability_reliable(WhenFull::DEFAULT)
                .history(History::KeepLast { depth: 30 })
        } else {
            QosProfile::subscription_default().history(History::KeepLast { depth: 5 })
        }
    }
}

/// A node named `name` in namespace `/signnav`.
pub fn node(context: &Context, name: &str) -> Result<Node, RosError> {
    let name = NodeName::new("/signnav", name).map_err(|e| RosError::Dds(format!("{e:?}")))?;
    context
        .new_node(name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| RosError::Dds(format!("{e:?}")))
}

/// Runs the node's spinner (discovery and graph bookkeeping that matched-reader counts
/// rely on) on a thread of its own for the life of the process.
pub fn spawn_spinner(node: &mut Node) -> Result<(), RosError> {
    let spinner = node.spinner().map_err(|e| RosError::Dds(e.to_string()))?;
    std::thread::Builder::new()
        .name("ros-spinner".into())
        .spawn(move || {
            if let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                if let Err(e) = runtime.block_on(spinner.spin()) {
                    tracing::warn!("ROS spinner stopped: {e}");
                }
            }
        })
        .map_err(|e| RosError::Dds(format!("cannot start the spinner thread: {e}")))?;
    Ok(())
}

/// A topic by absolute name and type.
pub fn topic(
    node: &Node,
    name: &str,
    package: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic, RosError> {
    let name = Name::parse(name).map_err(|e| RosError::Dds(format!("topic {name:?}: {e:?}")))?;
    node.create_topic(&name, MessageTypeName::new(package, type_name), qos)
        .map_err(|e| RosError::Dds(e.to_string()))
}
