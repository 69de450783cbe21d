"""A ROS 2 peer on the real stack (rclpy over Fast DDS) for signnav's interop tests.

  peer.py images --count N [--rate-hz R] [--encoding bgr8|rgb8]
      waits (bounded) for a subscriber on /camera/image_raw, then publishes N 640x480
      frames with a moving pattern; prints {"published": N, ...} as JSON.
  peer.py receive --count N [--seconds S]
      subscribes (reliable) to /camera/image_raw until N frames came or S seconds passed;
      prints {"received": n, "bytes": ..., "encodings": [...]} as JSON.
  peer.py listen --seconds S
      subscribes to what signnav publishes (/signnav/goal and /signnav/belief_pose as
      geometry_msgs/PoseStamped, /signnav/sign_json, /signnav/events and /signnav/trigger
      as std_msgs/String, and /signnav/sign as signloc_msgs/Sign where that package is
      importable: build_signloc_msgs.py builds it) until S seconds pass or a
      mission-ending event arrives; prints counts and what it decoded as JSON.
  peer.py ride --level-change K [--seconds S]
      the mission's side of signnav's level interface (docs/FORMATS.md section 6): waits
      for a /signnav/level_state offering a ride of K levels, publishes a request on
      /signnav/level_request, and waits for the robot to answer it arrived or refused;
      prints the states it saw as JSON.

Every wait is bounded. Run it inside a private network namespace (the tests do).
SIGTERM or SIGINT ends a wait early and the peer still prints what it saw: a test that
stops it (the mission ended without an event it heard) reads a summary, not a silence.
"""

import argparse
import json
import math
import signal
import sys
import time

import rclpy
from rclpy.signals import SignalHandlerOptions
from geometry_msgs.msg import PoseStamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, LaserScan
from std_msgs.msg import String

try:  # RViz's and Nav2's messages, for `ros mission`'s live markers and path
    from nav_msgs.msg import Path
    from visualization_msgs.msg import MarkerArray
except ImportError as error:  # noqa: F841 - said in the summary
    Path = MarkerArray = None
    MARKERS_MISSING = str(error)
else:
    MARKERS_MISSING = None

try:
    from signloc_msgs.msg import Sign
except ImportError as error:
    Sign = None
    SIGN_MISSING = str(error)


def publish_images(node, count, rate_hz, encoding):
    qos = QoSProfile(
        depth=30,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
    )
    pub = node.create_publisher(Image, "/camera/image_raw", qos)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    if pub.get_subscription_count() == 0:
        print(json.dumps({"published": 0, "error": "no subscriber within 20 s"}))
        return 1
    # Matching is two-sided: give the reader's side a moment too.
    time.sleep(0.5)
    width, height = 640, 480
    row = bytes((x * 255 // (width - 1)) for x in range(width))
    period = 1.0 / rate_hz
    for i in range(count):
        msg = Image()
        now = node.get_clock().now().to_msg()
        msg.header.stamp = now
        msg.header.frame_id = "camera_optical"
        msg.height, msg.width = height, width
        msg.encoding = encoding
        msg.is_bigendian = 0
        msg.step = width * 3
        shade = (i * 8) % 256
        pixel_row = bytearray()
        for v in row:
            pixel_row += bytes((v, shade, 255 - v))
        msg.data = bytes(pixel_row) * height
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.0)
        time.sleep(period)
    # Let reliable delivery finish before the participant goes away.
    end = time.monotonic() + 2.0
    while time.monotonic() < end and not STOP["asked"]:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"published": count, "bytes_each": width * height * 3,
                      "encoding": encoding}))
    return 0


def receive_images(node, count, seconds):
    got = {"received": 0, "bytes": 0, "encodings": set(), "sizes": set()}

    def on_image(msg):
        got["received"] += 1
        got["bytes"] += len(msg.data)
        got["encodings"].add(msg.encoding)
        got["sizes"].add(f"{msg.width}x{msg.height}")

    qos = QoSProfile(depth=30, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Image, "/camera/image_raw", on_image, qos)
    print(json.dumps({"receiving": True}), flush=True)
    deadline = time.monotonic() + seconds
    while got["received"] < count and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"received": got["received"], "bytes": got["bytes"],
                      "encodings": sorted(got["encodings"]), "sizes": sorted(got["sizes"])}))
    return 0


def listen(node, seconds):
    seen = {
        "goals": [],
        "beliefs": 0,
        "signs": [],
        "events": [],
        "trigger": 0,
        "sign_msgs": [],
        "scans": 0,
        "scan_rays": None,
        "scan_frame": None,
        "marker_arrays": 0,
        "marker_namespaces": set(),
        "marker_texts": [],
        "paths": 0,
        "path_frames": set(),
        "path_lengths": set(),
    }

    def on_goal(msg):
        p = msg.pose.position
        q = msg.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        seen["goals"].append({"frame_id": msg.header.frame_id, "x": p.x, "y": p.y,
                              "yaw": yaw, "stamp_s": msg.header.stamp.sec})

    def on_belief(msg):
        seen["beliefs"] += 1

    def on_sign(msg):
        seen["signs"].append(json.loads(msg.data))

    def on_event(msg):
        seen["events"].append(json.loads(msg.data))

    def on_sign_msg(msg):
        seen["sign_msgs"].append({
            "frame_id": msg.header.frame_id,
            "elements": [{"place": e.place, "directions": list(e.directions),
                          "probs": list(e.probs)} for e in msg.elements],
        })

    def on_scan(msg):
        seen["scans"] += 1
        seen["scan_rays"] = len(msg.ranges)
        seen["scan_frame"] = msg.header.frame_id

    def on_markers(msg):
        seen["marker_arrays"] += 1
        for m in msg.markers:
            seen["marker_namespaces"].add(m.ns)
            if m.text and m.ns == "board_text":
                seen["marker_texts"].append(m.text)

    def on_path(msg):
        seen["paths"] += 1
        seen["path_frames"].add(msg.header.frame_id)
        seen["path_lengths"].add(len(msg.poses))

    def on_trigger(msg):
        json.loads(msg.data)
        seen["trigger"] += 1

    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(PoseStamped, "/signnav/goal", on_goal, qos)
    node.create_subscription(PoseStamped, "/signnav/belief_pose", on_belief, qos)
    node.create_subscription(String, "/signnav/sign_json", on_sign, qos)
    node.create_subscription(String, "/signnav/events", on_event, qos)
    node.create_subscription(String, "/signnav/trigger", on_trigger, qos)
    sensor_qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    node.create_subscription(LaserScan, "/scan", on_scan, sensor_qos)
    if Sign is not None:
        node.create_subscription(Sign, "/signnav/sign", on_sign_msg, qos)
    if MarkerArray is not None:
        node.create_subscription(MarkerArray, "/signnav/markers", on_markers, qos)
        node.create_subscription(Path, "/signnav/path", on_path, qos)
    print(json.dumps({"listening": True}), flush=True)
    deadline = time.monotonic() + seconds
    ended_at = None
    while time.monotonic() < deadline and not STOP["asked"]:
        rclpy.spin_once(node, timeout_sec=0.05)
        if ended_at is None and any(
            e.get("kind") in ("arrived", "gave_up", "stopped") for e in seen["events"]
        ):
            ended_at = time.monotonic()
        if ended_at is not None and time.monotonic() - ended_at > 1.0:
            break
    summary = {
        "stopped_by_signal": STOP["asked"],
        "goals": len(seen["goals"]),
        "goal_frames": sorted({g["frame_id"] for g in seen["goals"]}),
        "goals_finite": all(math.isfinite(g["x"]) and math.isfinite(g["y"])
                            for g in seen["goals"]),
        "first_goal": seen["goals"][0] if seen["goals"] else None,
        "beliefs": seen["beliefs"],
        "sign_ids": [s.get("sign_id") for s in seen["signs"]],
        "sign_places": sorted({c["place"] for s in seen["signs"] for c in s.get("cues", [])}),
        "event_kinds": [e.get("kind") for e in seen["events"]],
        "trigger": seen["trigger"],
        "scans": seen["scans"],
        "scan_rays": seen["scan_rays"],
        "scan_frame": seen["scan_frame"],
        "sign_type": "signloc_msgs/Sign" if Sign is not None else None,
        "sign_type_missing": None if Sign is not None else SIGN_MISSING,
        "sign_msgs": seen["sign_msgs"],
        "markers_missing": MARKERS_MISSING,
        "marker_arrays": seen["marker_arrays"],
        "marker_namespaces": sorted(seen["marker_namespaces"]),
        "marker_board_texts": seen["marker_texts"][-20:],
        "paths": seen["paths"],
        "path_frames": sorted(seen["path_frames"]),
        "path_lengths": sorted(seen["path_lengths"]),
        "sign_json_cues": [[{"place": c["place"], "dir": c.get("dir")} for c in s.get("cues", [])]
                           for s in seen["signs"]],
    }
    print(json.dumps(summary))
    return 0


def ride(node, level_change, seconds):
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     history=HistoryPolicy.KEEP_LAST)
    states = []
    node.create_subscription(String, "/signnav/level_state",
                             lambda msg: states.append(json.loads(msg.data)), qos)
    pub = node.create_publisher(String, "/signnav/level_request", qos)
    deadline = time.monotonic() + seconds
    offered = None
    while time.monotonic() < deadline and offered is None and not STOP["asked"]:
        rclpy.spin_once(node, timeout_sec=0.05)
        offered = next((s for s in states
                        if any(w.get("level_change") == level_change
                               for w in s.get("ways_here", []))), None)
    result = {"offered": offered, "sent": False, "answer": None}
    if offered is not None:
        # The robot's subscriber may match a moment after its publisher did.
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        request_id = 7
        pub.publish(String(data=json.dumps({"request_id": request_id,
                                            "level_change": level_change})))
        result["sent"] = True
        while time.monotonic() < deadline and result["answer"] is None and not STOP["asked"]:
            rclpy.spin_once(node, timeout_sec=0.05)
            result["answer"] = next((s for s in states if s.get("request_id") == request_id
                                     and s.get("phase") in ("arrived", "refused")), None)
        result["phases"] = sorted({s.get("phase") for s in states
                                   if s.get("request_id") == request_id})
    print(json.dumps(result))
    return 0


STOP = {"asked": False}


def ask_to_stop(_signum, _frame):
    STOP["asked"] = True


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="mode", required=True)
    images = sub.add_parser("images")
    images.add_argument("--count", type=int, default=30)
    images.add_argument("--rate-hz", type=float, default=10.0)
    images.add_argument("--encoding", default="bgr8", choices=["bgr8", "rgb8"])
    rec = sub.add_parser("receive")
    rec.add_argument("--count", type=int, default=30)
    rec.add_argument("--seconds", type=float, default=60.0)
    lis = sub.add_parser("listen")
    lis.add_argument("--seconds", type=float, default=60.0)
    rid = sub.add_parser("ride")
    rid.add_argument("--level-change", type=int, default=1)
    rid.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    # rclpy's own handlers would shut the context down under a spin and lose the
    # summary; ours only ask the wait loop to end.
    signal.signal(signal.SIGTERM, ask_to_stop)
    signal.signal(signal.SIGINT, ask_to_stop)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("signnav_peer")
    try:
        if args.mode == "images":
            return publish_images(node, args.count, args.rate_hz, args.encoding)
        if args.mode == "receive":
            return receive_images(node, args.count, min(args.seconds, 600.0))
        if args.mode == "ride":
            return ride(node, args.level_change, min(args.seconds, 600.0))
        return listen(node, min(args.seconds, 600.0))
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
