"""An independent reader of signnav's MCAP files (tests/mcap_files.rs runs it).

Reads the file with the `mcap` package and decodes every message with
`mcap-ros2-support` from the schema the file carries, as Foxglove does; where rclpy and the
ROS 2 message packages are importable (`--rclpy`), also decodes the same bytes with
`rclpy.serialization` and checks both agree. Prints one JSON summary on stdout.

`read_mcap.py FILE`: the whole file through its summary and index.
`read_mcap.py FILE --stream`: a file cut short (a killed run): records read in order
until the cut, no summary needed.
"""
import json
import sys

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Message, Channel, Schema
from mcap_ros2.decoder import DecoderFactory


def rclpy_types():
    """Message classes by type name, for the types whose Python packages are installed."""
    types = {}
    try:
        from rclpy.serialization import deserialize_message
    except ImportError:
        return None, types
    for name in [
        "nav_msgs/Odometry",
        "nav_msgs/Path",
        "sensor_msgs/LaserScan",
        "geometry_msgs/PoseStamped",
        "std_msgs/String",
        "visualization_msgs/MarkerArray",
    ]:
        package, kind = name.split("/")
        try:
            module = __import__(f"{package}.msg", fromlist=[kind])
            types[name] = getattr(module, kind)
        except (ImportError, AttributeError):
            pass
    return deserialize_message, types


def agree(name, ours, theirs):
    """A field or two read both ways must be the same."""
    if name == "nav_msgs/Odometry":
        return (
            ours.pose.pose.position.x == theirs.pose.pose.position.x
            and ours.child_frame_id == theirs.child_frame_id
        )
    if name == "sensor_msgs/LaserScan":
        return len(ours.ranges) == len(theirs.ranges) and ours.header.frame_id == theirs.header.frame_id
    if name == "visualization_msgs/MarkerArray":
        return [m.text for m in ours.markers] == [m.text for m in theirs.markers]
    if name == "std_msgs/String":
        return ours.data == theirs.data
    if name == "geometry_msgs/PoseStamped":
        return ours.pose.position.y == theirs.pose.position.y
    if name == "nav_msgs/Path":
        return len(ours.poses) == len(theirs.poses)
    return True


def stream(path):
    """A cut file: whole records until the cut."""
    messages, topics, error = 0, {}, None
    channels = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    messages += 1
                    topic = channels.get(record.channel_id, "?")
                    topics[topic] = topics.get(topic, 0) + 1
        except Exception as e:  # the cut: whatever the reader raises there
            error = f"{type(e).__name__}: {e}"
    print(json.dumps({"messages": messages, "topics": topics, "stopped_by": error}))


def full(path, use_rclpy):
    deserialize, types = rclpy_types() if use_rclpy else (None, {})
    summary_out = {
        "topics": {},
        "tf_frames": [],
        "scan_ranges": [],
        "boards_text": [],
        "floor_plan_namespaces": {},
        "topo_map_namespaces": {},
        "report": None,
        "events": [],
        "goal_frames": [],
        "rclpy_checked": 0,
        "rclpy_disagreed": [],
        "rclpy_types": sorted(types),
    }
    frames = set()
    scan_lengths = set()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        summary_out["profile"] = reader.get_header().profile
        summary_out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        summary_out["attachments"] = {
            a.name: {"media_type": a.media_type, "data": a.data.decode("utf-8")}
            for a in reader.iter_attachments()
        }
        summary_out["statistics_messages"] = summary.statistics.message_count
        summary_out["channels"] = {
            ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()
        }
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            topic = channel.topic
            entry = summary_out["topics"].setdefault(topic, {"type": schema.name, "count": 0})
            entry["count"] += 1
            if schema.name in types:
                theirs = deserialize(message.data, types[schema.name])
                summary_out["rclpy_checked"] += 1
                if not agree(schema.name, decoded, theirs):
                    summary_out["rclpy_disagreed"].append(topic)
            if topic == "/tf":
                for t in decoded.transforms:
                    frames.add((t.header.frame_id, t.child_frame_id))
            elif topic == "/scan":
                scan_lengths.add(len(decoded.ranges))
            elif topic == "/tf_static":
                for t in decoded.transforms:
                    frames.add((t.header.frame_id, t.child_frame_id))
            elif topic == "/camera/depth/image_raw":
                assert len(decoded.data) == decoded.step * decoded.height, "depth size"
                summary_out.setdefault("depth_sizes", set()).add((decoded.width, decoded.height, decoded.encoding))
            elif topic == "/camera/image_raw":
                assert len(decoded.data) == decoded.step * decoded.height, "image size"
                summary_out.setdefault("image_sizes", set()).add((decoded.width, decoded.height, decoded.encoding))
            elif topic == "/signnav/boards":
                summary_out["boards_text"] = [m.text for m in decoded.markers if m.text]
            elif topic == "/signnav/floor_plan":
                for m in decoded.markers:
                    ns = summary_out["floor_plan_namespaces"]
                    ns[m.ns] = ns.get(m.ns, 0) + 1
            elif topic == "/signnav/topo_map":
                for m in decoded.markers:
                    ns = summary_out["topo_map_namespaces"]
                    ns[m.ns] = ns.get(m.ns, 0) + 1
            elif topic == "/signnav/report":
                summary_out["report"] = json.loads(decoded.data)
            elif topic == "/signnav/events":
                summary_out["events"].append(json.loads(decoded.data)["kind"])
            elif topic == "/signnav/goal":
                summary_out["goal_frames"].append(decoded.header.frame_id)
    summary_out["tf_frames"] = sorted(f"{a}->{b}" for a, b in frames)
    summary_out["scan_ranges"] = sorted(scan_lengths)
    summary_out["image_sizes"] = sorted(list(x) for x in summary_out.get("image_sizes", set()))
    summary_out["depth_sizes"] = sorted(list(x) for x in summary_out.get("depth_sizes", set()))
    summary_out["goal_frames"] = sorted(set(summary_out["goal_frames"]))
    print(json.dumps(summary_out))


if __name__ == "__main__":
    if "--stream" in sys.argv:
        stream(sys.argv[1])
    else:
        full(sys.argv[1], "--rclpy" in sys.argv)
