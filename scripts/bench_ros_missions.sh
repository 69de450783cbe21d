#!/usr/bin/env bash
# Whole missions over real DDS (not a test): for each case, `signnav sim-robot` (rendered
# camera, depth, odometry, /scan, the level interface) and `signnav ros mission` run as two
# processes; success is what the robot says (`sim-robot --goal`: it ended within 1.5 m of
# the place), not what the mission claims. The mission is not told where the robot
# starts: it follows corridors by laser, reads boards from camera crops (by default with
# the offline reader on its own CPU; PARSER=vlm asks a `signnav vlm-replay` server keyed
# by the crop's content), reads door plates by OCR, rides lifts through the level
# interface, and localizes on the floor plan from what it read.
# Missions run in wall time (10 Hz ticks): a case takes as long as the robot drives, so
# the release build is used (a debug build falls behind the camera on 2 cores).
# Runs inside a private network namespace with only loopback up (needs root).
#   bash scripts/bench_ros_missions.sh [MAX_TIME_S]   (default 600; PARSER=offline|vlm)
# With PARSER=vlm, VLM_OUTAGE_S=60 makes the vlm-replay server answer 503 for 60 s from
# 30 s after its first request (an endpoint that goes down mid-mission and comes back);
# CASES="hospital 8 Tower B" runs those cases only (one per line); SIM_ROBOT_ARGS adds
# flags to every sim-robot (e.g. "--camera-width-px 1280 --camera-height-px 960").
set -euo pipefail
cd "$(dirname "$0")/.."
MAX_TIME_S=${1:-600}
PARSER=${PARSER:-offline}
case "$PARSER" in offline|vlm) ;; *) echo "PARSER must be offline or vlm" >&2; exit 2 ;; esac
VLM_OUTAGE_S=${VLM_OUTAGE_S:-}
if [ -n "$VLM_OUTAGE_S" ] && [ "$PARSER" != vlm ]; then
  echo "VLM_OUTAGE_S needs PARSER=vlm" >&2
  exit 2
fi
bash scripts/fetch_models.sh
cargo build --release --features ros --quiet
OUT=$(mktemp -d)
# Its own copy of the binary: a rebuild during the run does not change it.
cp target/release/signnav "$OUT/signnav"
SIM_ROBOT_ARGS=${SIM_ROBOT_ARGS:-}
export SIGNNAV=$OUT/signnav SIGNNAV_MODELS=$PWD/.cache/models MAX_TIME_S OUT PARSER VLM_OUTAGE_S SIM_ROBOT_ARGS
# map start-node goal
if [ -n "${CASES:-}" ]; then
  printf '%s\n' "$CASES" > "$OUT/cases"
else
cat > "$OUT/cases" <<'CASES'
hospital 8 Tower B
hospital 15 Emergency
campus 2 Library
campus 30 Bus Stop
mall 2 Cinema
mall 8 Taxi Stand
campus 9 Robotics Lab
CASES
fi
unshare -n sh -c '
set -e
ip link set lo up
i=0
while read -r map start goal; do
  i=$((i + 1))
  export ROS_DOMAIN_ID=$((60 + i))
  if [ "$PARSER" = vlm ]; then
    OUTAGE=
    [ -n "$VLM_OUTAGE_S" ] && OUTAGE="--outage-after-s 30 --outage-for-s $VLM_OUTAGE_S"
    # shellcheck disable=SC2086
    "$SIGNNAV" -q vlm-replay --port 0 --map "maps/$map.geojson" $OUTAGE > "$OUT/url_$i" &
    V=$!
    for k in $(seq 50); do [ -s "$OUT/url_$i" ] && break; sleep 0.1; done
    READ="--parser vlm --endpoint $(head -n 1 "$OUT/url_$i")/v1 --samples 1"
  else
    V=
    READ="--parser offline"
  fi
  # shellcheck disable=SC2086
  "$SIGNNAV" -q sim-robot --localhost-only $SIM_ROBOT_ARGS --map "maps/$map.geojson" --start "$start" \
    --goal "$goal" --duration-s $((MAX_TIME_S + 600)) > "$OUT/robot_$i.json" &
  R=$!
  # shellcheck disable=SC2086
  "$SIGNNAV" -q ros mission --localhost-only --map "maps/$map.geojson" --goal "$goal" \
    $READ --max-time-s "$MAX_TIME_S" \
    --report "$OUT/report_$i.json" > /dev/null 2>"$OUT/mission_$i.err" || true
  kill -TERM $R
  wait $R || true
  [ -n "$V" ] && kill $V || true
  echo "$map|$start|$goal|$OUT/robot_$i.json|$OUT/report_$i.json"
done < "$OUT/cases"
' | python3 scripts/ros_missions_table.py
