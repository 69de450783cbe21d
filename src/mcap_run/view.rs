//! What a run shows, as ROS 2 messages: `RunView` turns the mission's streams (world
//! calls, belief samples, events, tree ticks) and a simulated robot's drivers into the
//! messages of each channel, and remembers what that needs between calls: the last
//! odometry, the openings its handles refer to, the map-from-odometry the belief gives,
//! the boards read so far. The MCAP writer (`McapRun`) and the live markers of `ros
//! mission` both take what it gives.

use super::markers;
use super::*;

/// A message of one of the run's channels.
#[derive(Clone, Debug, PartialEq)]
pub enum RunMessage {
    Tf(TfMessage),
    Odometry(Box<Odometry>),
    Scan(LaserScan),
    Image(Box<msg::Image>),
    Pose(PoseStamped),
    Markers(MarkerArray),
    Text(StringMessage),
}

impl RunMessage {
    /// The message as CDR, as a bag holds it.
    pub fn to_cdr(&self) -> Result<Vec<u8>, cdr_encoding::Error> {
        match self {
            RunMessage::Tf(m) => msg::to_cdr(m),
            RunMessage::Odometry(m) => msg::to_cdr(m),
            RunMessage::Scan(m) => msg::to_cdr(m),
            RunMessage::Image(m) => msg::to_cdr(m),
            RunMessage::Pose(m) => msg::to_cdr(m),
            RunMessage::Markers(m) => msg::to_cdr(m),
            RunMessage::Text(m) => msg::to_cdr(m),
        }
    }
}

/// A message for a channel at a time of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Out {
    pub topic: &'static str,
    pub t_s: f64,
    pub message: RunMessage,
}

fn out(topic: &'static str, t_s: f64, message: RunMessage) -> Out {
    Out {
        topic,
        t_s,
        message,
    }
}

/// Counts one more message of a stream; true for the 1st, (every+1)-th, ... (never for
/// `every` 0).
fn nth(seen: &mut u64, every: u64) -> bool {
    *seen += 1;
    every > 0 && (*seen - 1) % every == 0
}

fn json<T: Serialize>(topic: &'static str, t_s: f64, value: &T) -> Out {
    let data = serde_json::to_string(value).unwrap_or_default();
    out(topic, t_s, RunMessage::Text(StringMessage { data }))
}

/// The run as its channels show it.
pub struct RunView {
    dt_s: f64,
    options: McapOptions,
    plan: Arc<FloorPlan>,
    /// The plan's corridors, ray-cast for the scan where the world gives a true pose.
    corridors: CorridorSpace,
    odometry: Option<Pose2>,
    /// Openings of the last `Localized`, by handle: where a `TakeOpening` heads.
    openings: Vec<Opening>,
    /// map_from_odom from the belief's best hypothesis: (yaw, x, y, z).
    map_from_odom: Option<(f64, f64, f64, f64)>,
    goal: Option<MotionCommand>,
    boards: markers::BoardsRead,
    /// Whether the world streams its drivers' odometry and truth every tick (a simulated
    /// robot); otherwise (a replay, a robot) odometry comes from the mission's own calls.
    drivers: bool,
    /// The tick of the last truth shown.
    truth_tick: Option<u64>,
    /// The latest run time seen (a simulated camera's frames are logged at it).
    last_t_s: f64,
    /// A robot's scans and frames taken in, and the sensor frames given a static tf.
    robot_scans: u64,
    robot_images: u64,
    robot_depths: u64,
    static_frames: Vec<String>,
}

impl RunView {
    pub fn new(plan: Arc<FloorPlan>, dt_s: f64, options: McapOptions) -> RunView {
        let corridors =
            CorridorSpace::from_plan(&plan, crate::sim::corridors::DEFAULT_CORRIDOR_WIDTH_M);
        RunView {
            dt_s: if dt_s.is_finite() && dt_s > 0.0 {
                dt_s
            } else {
                0.1
            },
            options,
            plan,
            corridors,
            odometry: None,
            openings: Vec::new(),
            map_from_odom: None,
            goal: None,
            boards: markers::BoardsRead::default(),
            drivers: false,
            truth_tick: None,
            last_t_s: 0.0,
            robot_scans: 0,
            robot_images: 0,
            robot_depths: 0,
            static_frames: Vec::new(),
        }
    }

    /// The floor plan's markers (map frame), shown once at the start.
    pub fn floor_plan(&self, t_s: f64) -> Out {
        let markers = markers::floor_plan(&self.plan, stamp(t_s));
        out(FLOOR_PLAN, t_s, RunMessage::Markers(markers))
    }

    /// The last odometry pose seen (odometry frame).
    pub fn odometry(&self) -> Option<Pose2> {
        self.odometry
    }

    /// One world call of the mission, as it was made.
    pub fn call(&mut self, call: &RecordedCall) -> Vec<Out> {
        let t_s = call.tick as f64 * self.dt_s;
        let mut shown = Vec::new();
        match (&call.request, &call.response) {
            (
                _,
                WorldResponse::Localized {
                    odometry, openings, ..
                },
            ) => {
                if !openings.is_empty() {
                    self.openings = openings.clone();
                }
                if !self.drivers {
                    self.odometry = Some(*odometry);
                    shown.extend(self.odometry_messages(t_s, *odometry));
                }
            }
            (WorldRequest::Drive { command, .. }, _) if self.goal.as_ref() != Some(command) => {
                self.goal = Some(command.clone());
                if let Some(goal) = self.goal_pose(command) {
                    let pose = pose_stamped("odom", t_s, goal);
                    shown.push(out(GOAL, t_s, RunMessage::Pose(pose)));
                }
            }
            (WorldRequest::Stop, _) => self.goal = None,
            (WorldRequest::Sightings, WorldResponse::Sightings { signs }) => {
                self.boards.seen(signs);
            }
            (WorldRequest::ReadSign { track_id }, WorldResponse::Reading { result }) => {
                if let Some(array) = self.boards.read(*track_id, result, stamp(t_s)) {
                    shown.push(out(BOARDS, t_s, RunMessage::Markers(array)));
                }
            }
            (
                _,
                WorldResponse::GroundTruth {
                    pose: Some(truth), ..
                },
            ) if !self.drivers => {
                shown.extend(self.truth(call.tick, t_s, *truth));
            }
            _ => {}
        }
        shown
    }

    /// What the robot's drivers published at the end of a tick (a simulated robot): the
    /// odometry with its tf, and the truth with the scan a laser would take there.
    pub fn drivers(&mut self, t_s: f64, odometry: Pose2, truth: Option<Pose2>) -> Vec<Out> {
        self.drivers = true;
        self.last_t_s = t_s;
        self.odometry = Some(odometry);
        let mut shown = self.odometry_messages(t_s, odometry);
        if let Some(truth) = truth {
            let tick = (t_s / self.dt_s).round() as u64;
            shown.extend(self.truth(tick, t_s, truth));
        }
        shown
    }

    /// A robot's odometry as its drivers sent it (a robot's mission).
    pub fn robot_odometry(&mut self, t_s: f64, pose: Pose2) -> Vec<Out> {
        self.drivers = true;
        self.odometry = Some(pose);
        self.odometry_messages(t_s, pose)
    }

    /// A robot's scan, every `scan_every_ticks`-th, re-stamped with the run's clock.
    pub fn robot_scan(&mut self, t_s: f64, scan: &LaserScan) -> Vec<Out> {
        if !nth(&mut self.robot_scans, self.options.scan_every_ticks) {
            return Vec::new();
        }
        let mut scan = scan.clone();
        scan.header.stamp = stamp(t_s);
        let mut shown = self.static_frame(t_s, &scan.header.frame_id);
        shown.push(out(SCAN, t_s, RunMessage::Scan(scan)));
        shown
    }

    /// A robot's camera frame, every `image_every_frames`-th, re-stamped.
    pub fn robot_image(&mut self, t_s: f64, image: &msg::Image) -> Vec<Out> {
        if !nth(&mut self.robot_images, self.options.image_every_frames) {
            return Vec::new();
        }
        let mut image = image.clone();
        image.header.stamp = stamp(t_s);
        vec![out(IMAGE, t_s, RunMessage::Image(Box::new(image)))]
    }

    /// A robot's depth frame, every `image_every_frames`-th, re-stamped.
    pub fn robot_depth(&mut self, t_s: f64, depth: &msg::Image) -> Vec<Out> {
        if !nth(&mut self.robot_depths, self.options.image_every_frames) {
            return Vec::new();
        }
        let mut depth = depth.clone();
        depth.header.stamp = stamp(t_s);
        vec![out(DEPTH, t_s, RunMessage::Image(Box::new(depth)))]
    }

    /// A simulated camera's rendered frame (rgb8, frame `camera`) and its depth (32FC1,
    /// metres), every `image_every_frames`-th, at the latest run time.
    pub fn camera_frame(&mut self, rgb: &image::RgbImage, depth_m: &[f32]) -> Vec<Out> {
        let t_s = self.last_t_s;
        let header = Header {
            stamp: stamp(t_s),
            frame_id: "camera".into(),
        };
        let image = msg::Image {
            header: header.clone(),
            height: rgb.height(),
            width: rgb.width(),
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: rgb.width() * 3,
            data: rgb.as_raw().clone(),
        };
        let mut shown = self.robot_image(t_s, &image);
        let pixels = (rgb.width() as usize) * (rgb.height() as usize);
        if depth_m.len() == pixels {
            let depth = msg::Image {
                header,
                height: rgb.height(),
                width: rgb.width(),
                encoding: "32FC1".into(),
                is_bigendian: 0,
                step: rgb.width() * 4,
                data: depth_m.iter().flat_map(|d| d.to_le_bytes()).collect(),
            };
            shown.extend(self.robot_depth(t_s, &depth));
        }
        shown
    }

    /// The first message in a sensor frame other than `base_link`: a static tf putting it
    /// at `base_link` (the mission is not told where the sensor is mounted).
    fn static_frame(&mut self, t_s: f64, frame: &str) -> Vec<Out> {
        if frame.is_empty() || frame == "base_link" || self.static_frames.iter().any(|f| f == frame)
        {
            return Vec::new();
        }
        self.static_frames.push(frame.to_string());
        let transforms = vec![TransformStamped {
            header: Header {
                stamp: stamp(t_s),
                frame_id: "base_link".into(),
            },
            child_frame_id: frame.to_string(),
            transform: msg::Transform::default(),
        }];
        vec![out(
            TF_STATIC,
            t_s,
            RunMessage::Tf(TfMessage { transforms }),
        )]
    }

    fn truth(&mut self, tick: u64, t_s: f64, truth: Pose2) -> Vec<Out> {
        // A mission may ask for the truth twice in a tick (at its start and its end).
        if self.truth_tick.replace(tick) == Some(tick) {
            return Vec::new();
        }
        let mut shown = vec![out(
            TRUTH,
            t_s,
            RunMessage::Pose(pose_stamped("map", t_s, level_pose(truth))),
        )];
        let every = self.options.scan_every_ticks;
        if every > 0 && tick % every == 0 {
            shown.push(out(SCAN, t_s, RunMessage::Scan(self.scan(t_s, truth))));
        }
        shown
    }

    /// The belief's best hypothesis: map -> odom from here on, and the pose it puts the
    /// robot at.
    pub fn belief(&mut self, sample: &BeliefSample) -> Vec<Out> {
        let Some(node) = self
            .plan
            .node_index(sample.top_node)
            .map(|n| &self.plan.nodes[n])
        else {
            return Vec::new();
        };
        let yaw = sample.yaw_deg.to_radians();
        let odometry = self.odometry.unwrap_or(Pose2 {
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            level: 0,
        });
        let (s, c) = yaw.sin_cos();
        let x = node.x_m - (c * odometry.x_m - s * odometry.y_m);
        let y = node.y_m - (s * odometry.x_m + c * odometry.y_m);
        let z = (node.level - odometry.level) as f64 * LEVEL_HEIGHT_M;
        self.map_from_odom = Some((yaw, x, y, z));
        let best = Pose2 {
            x_m: node.x_m,
            y_m: node.y_m,
            heading_rad: yaw + odometry.heading_rad,
            level: node.level,
        };
        let pose = pose_stamped("map", sample.t_s, level_pose(best));
        vec![out(BELIEF, sample.t_s, RunMessage::Pose(pose))]
    }

    /// The belief's mass on every node at an update (map frame).
    pub fn belief_mass(&mut self, snapshot: &crate::mission::BeliefSnapshot) -> Vec<Out> {
        let array = markers::belief_mass(&self.plan, snapshot, stamp(snapshot.t_s));
        vec![out(BELIEF_MASS, snapshot.t_s, RunMessage::Markers(array))]
    }

    /// A mission event, as JSON.
    pub fn event(&mut self, event: &MissionEvent) -> Vec<Out> {
        vec![json(EVENTS, event.t_s, event)]
    }

    /// A tick of the tree, as JSON.
    pub fn tick(&mut self, entry: &TickLogEntry) -> Vec<Out> {
        vec![json(TREE, entry.t_s, entry)]
    }

    /// The end of the run: the robot's own map and the report.
    pub fn finish(&mut self, outcome: &MissionOutcome) -> Vec<Out> {
        let t_s = outcome.report.sim_time_s;
        let topo = markers::topo_map(&outcome.topomap, stamp(t_s));
        vec![
            out(TOPO_MAP, t_s, RunMessage::Markers(topo)),
            json(REPORT, t_s, &outcome.report),
        ]
    }

    fn odometry_messages(&self, t_s: f64, odometry: Pose2) -> Vec<Out> {
        let header = Header {
            stamp: stamp(t_s),
            frame_id: "odom".into(),
        };
        let pose = level_pose(odometry);
        let odom = Odometry {
            header: header.clone(),
            child_frame_id: "base_link".into(),
            pose: msg::PoseWithCovariance {
                pose,
                covariance: [0.0; 36],
            },
            twist: msg::TwistWithCovariance {
                twist: msg::Twist::default(),
                covariance: [0.0; 36],
            },
        };
        let mut transforms = vec![TransformStamped {
            header,
            child_frame_id: "base_link".into(),
            transform: msg::Transform {
                translation: pose.position,
                rotation: pose.orientation,
            },
        }];
        if let Some((yaw, x, y, z)) = self.map_from_odom {
            transforms.push(TransformStamped {
                header: Header {
                    stamp: stamp(t_s),
                    frame_id: "map".into(),
                },
                child_frame_id: "odom".into(),
                transform: msg::Transform {
                    translation: msg::Vector3 { x, y, z },
                    rotation: msg::Quaternion::from_yaw(yaw),
                },
            });
        }
        vec![
            out(ODOM, t_s, RunMessage::Odometry(Box::new(odom))),
            out(TF, t_s, RunMessage::Tf(TfMessage { transforms })),
        ]
    }

    /// Where a motion command heads, odometry frame: a servo viewpoint, or a few metres
    /// down the opening taken (as far as the belief expects the next junction).
    fn goal_pose(&self, command: &MotionCommand) -> Option<msg::Pose> {
        let here = self.odometry?;
        let pose = match command {
            MotionCommand::DriveToPose {
                x_m,
                y_m,
                heading_rad,
            } => Pose2 {
                x_m: *x_m,
                y_m: *y_m,
                heading_rad: *heading_rad,
                level: here.level,
            },
            MotionCommand::TakeOpening { opening, expect_m } => {
                let seen = self.openings.iter().find(|o| o.handle == *opening)?;
                let bearing = seen.bearing_deg?.to_radians();
                let ahead_m = expect_m
                    .filter(|m| m.is_finite() && *m > 0.0)
                    .unwrap_or(5.0);
                Pose2 {
                    x_m: here.x_m + ahead_m * bearing.cos(),
                    y_m: here.y_m + ahead_m * bearing.sin(),
                    heading_rad: bearing,
                    level: here.level,
                }
            }
            MotionCommand::Turn { heading_rad } => Pose2 {
                heading_rad: *heading_rad,
                ..here
            },
            MotionCommand::RejoinNearest => return None,
        };
        Some(level_pose(pose))
    }

    /// What a 2D laser on the robot would see: the plan's corridors ray-cast from the true
    /// pose, in the robot's frame (x forward), counter-clockwise from straight behind.
    fn scan(&self, t_s: f64, truth: Pose2) -> LaserScan {
        let ranges = self.corridors.ray_cast(
            truth.level,
            truth.x_m,
            truth.y_m,
            truth.heading_rad,
            SCAN_RAYS,
            f64::from(SCAN_RANGE_M),
        );
        let increment = std::f32::consts::TAU / SCAN_RAYS as f32;
        LaserScan {
            header: Header {
                stamp: stamp(t_s),
                frame_id: "base_link".into(),
            },
            angle_min: -std::f32::consts::PI,
            angle_max: -std::f32::consts::PI + increment * (SCAN_RAYS - 1) as f32,
            angle_increment: increment,
            time_increment: 0.0,
            scan_time: self.dt_s as f32,
            range_min: 0.05,
            range_max: SCAN_RANGE_M,
            ranges,
            intensities: Vec::new(),
        }
    }
}
