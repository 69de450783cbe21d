"""Formats the JSON summaries of `signnav ros watch` that scripts/bench_ros.sh prints."""
import json
import sys

frames = int(sys.argv[1])


def num(v, digits=1):
    return "-" if v is None else f"{v:.{digits}f}"


for line in sys.stdin:
    line = line.strip()
    if not line.startswith("{"):
        print(line)
        continue
    s = json.loads(line)
    got = s["frames_received"]
    print(
        f"  frames {got}/{frames} ({frames - got} lost) at {num(s['rate_hz'], 2)} Hz; "
        f"arrival latency median {num(s['latency_ms_median'])} ms, p95 {num(s['latency_ms_p95'])} ms"
    )
    if s["trigger_decisions"]:
        print(
            f"  frame to trigger decision median {num(s['frame_to_decision_ms_median'])} ms, "
            f"p95 {num(s['frame_to_decision_ms_p95'])} ms "
            f"({s['trigger_decisions']} decisions, {s['trigger_fired']} fired)"
        )
    print(f"  subscriber CPU {num(s['cpu_per_stream_s'], 3)} s per second of stream")
