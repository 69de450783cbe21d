"""Table of scripts/bench_ros_missions.sh: one line per mission from its robot summary and
mission report (read from stdin as `map|start|goal|robot.json|report.json`)."""
import json
import sys

print("| map | start | goal | robot at goal | ends m from goal | mission says | SPL (robot truth) | wall s | signs read | failed reads | viewpoint misses | corridors by laser | lift rides | plates seen |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
ok = n = 0
spls = []
for line in sys.stdin:
    parts = line.strip().split("|")
    if len(parts) != 5:
        continue
    m, start, goal, robot_path, report_path = parts
    n += 1
    try:
        report = json.load(open(report_path))
        robot = json.loads(open(robot_path).read().strip().splitlines()[-1])
    except (OSError, ValueError, IndexError) as e:
        print(f"| {m} | {start} | {goal} | no result ({e}) | | | | | | | | | | |")
        continue
    at = bool(robot.get("goal", {}).get("at_goal"))
    ok += at
    ros = report.get("ros") or {}
    spl = robot.get("goal", {}).get("spl", 0.0)
    spls.append(spl)
    wall_s = ros.get("wall_s") or report["sim_time_s"]
    failed = sum(1 for e in report.get("events", []) if e.get("kind") == "parse_failed")
    distance = robot.get("goal", {}).get("distance_m")
    distance = "other level" if distance is None else f"{distance:.1f}"
    print(f"| {m} | {start} | {goal} | {at} | {distance} | {report['stop_reason']} | {spl:.2f} | "
          f"{wall_s:.0f} | {report['signs_read']} | {failed} | {ros.get('viewpoint_misses', 0)} | "
          f"{ros.get('corridors_followed')} | "
          f"{ros.get('level_rides_made', 0)} | {ros.get('plates_seen')} |")
mean_spl = sum(spls) / len(spls) if spls else 0.0
print(f"\n{ok}/{n} missions ended at the goal, as judged by sim-robot; mean SPL {mean_spl:.2f}")
