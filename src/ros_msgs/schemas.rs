//! The `.msg` definitions of the messages in `ros_msgs`, as text: an MCAP file carries
//! each channel's schema in the `ros2msg` encoding (the message's own definition, then
//! every type it uses, each after a line of `=` and `MSG: package/Type`), which is what
//! Foxglove and `ros2 bag` decode the CDR bytes with. Field lists are Jazzy's, constants
//! and comments left out (a reader needs only the layout).

/// (type name, fields): every field's type fully qualified, so dependencies are found by
/// the names alone.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec"),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id",
    ),
    ("std_msgs/String", "string data"),
    (
        "std_msgs/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a",
    ),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z"),
    (
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    ),
    (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    ),
    (
        "geometry_msgs/PoseStamped",
        "std_msgs/Header header\ngeometry_msgs/Pose pose",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose pose\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist twist\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform",
    ),
    (
        "tf2_msgs/TFMessage",
        "geometry_msgs/TransformStamped[] transforms",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\n\
         geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    ),
    (
        "nav_msgs/Path",
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses",
    ),
    (
        "sensor_msgs/LaserScan",
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\n\
         float32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\n\
         float32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities",
    ),
    (
        "sensor_msgs/Image",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n\
         uint8 is_bigendian\nuint32 step\nuint8[] data",
    ),
    (
        "sensor_msgs/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data",
    ),
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v"),
    (
        "visualization_msgs/MeshFile",
        "string filename\nuint8[] data",
    ),
    (
        "visualization_msgs/Marker",
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
         geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\n\
         geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\
         string texture_resource\nsensor_msgs/CompressedImage texture\n\
         visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n\
         string mesh_resource\nvisualization_msgs/MeshFile mesh_file\n\
         bool mesh_use_embedded_materials",
    ),
    (
        "visualization_msgs/MarkerArray",
        "visualization_msgs/Marker[] markers",
    ),
];

const SEPARATOR: &str =
    "================================================================================";

fn fields_of(name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, fields)| *fields)
}

/// The message types a definition's fields name (`pkg/Type`, arrays stripped).
fn used_types(fields: &str) -> impl Iterator<Item = &str> {
    fields.lines().filter_map(|line| {
        let ty = line.split_whitespace().next()?;
        let ty = ty.split('[').next()?;
        ty.contains('/').then_some(ty)
    })
}

/// The `ros2msg` schema of `name` (e.g. `"nav_msgs/Odometry"`): its fields, then each type
/// it uses (depth first, each once). `None` for a type not defined here.
pub fn ros2msg(name: &str) -> Option<String> {
    let top = fields_of(name)?;
    let mut text = top.to_string();
    let mut done = vec![name];
    let mut stack: Vec<&str> = used_types(top).collect();
    stack.reverse();
    while let Some(ty) = stack.pop() {
        if done.contains(&ty) {
            continue;
        }
        done.push(ty);
        let fields = fields_of(ty)?;
        text.push_str(&format!("\n{SEPARATOR}\nMSG: {ty}\n{fields}"));
        let mut inner: Vec<&str> = used_types(fields).collect();
        inner.reverse();
        stack.extend(inner);
    }
    text.push('\n');
    Some(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_used_type_is_defined() {
        for (name, fields) in DEFINITIONS {
            for ty in used_types(fields) {
                assert!(fields_of(ty).is_some(), "{name} uses {ty}, not defined");
            }
            assert!(ros2msg(name).is_some());
        }
    }

    #[test]
    fn a_schema_lists_each_dependency_once_after_its_own_fields() {
        let text = ros2msg("nav_msgs/Odometry").unwrap();
        assert!(text.starts_with("std_msgs/Header header\n"));
        assert_eq!(text.matches("MSG: std_msgs/Header\n").count(), 1);
        assert_eq!(text.matches("MSG: geometry_msgs/Point\n").count(), 1);
        assert_eq!(text.matches("MSG: builtin_interfaces/Time\n").count(), 1);
        assert!(ros2msg("nav_msgs/Nothing").is_none());
    }
}
