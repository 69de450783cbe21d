#!/usr/bin/env bash
# ROS 2 bridge benchmark (not a test): `signnav sim-robot` streams 640x480 rgb8 frames at
# 10 Hz (standing in front of a board, so the trigger fires) over real DDS to
# `signnav ros watch` in another process, once as a bare
# subscriber and once running the OCR sign trigger on every frame. Prints, per run, the
# sustained frame rate, frames lost, stamp-to-arrival latency, frame-to-decision latency
# and the subscriber's CPU use per second of stream. Runs inside a private network
# namespace with only loopback up (needs root), so no DDS traffic leaves the machine.
#   bash scripts/bench_ros.sh [FRAMES]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
FRAMES=${1:-200}
bash scripts/fetch_models.sh
cargo build --release --all-features --quiet
export SIGNNAV=$PWD/target/release/signnav SIGNNAV_MODELS=$PWD/.cache/models FRAMES
unshare -n sh -c '
set -e
ip link set lo up
run() {
  export ROS_DOMAIN_ID=$1
  shift
  OUT=$(mktemp)
  "$SIGNNAV" -q ros watch --localhost-only --reliable --frames "$FRAMES" --timeout-s 600 "$@" > "$OUT" 2>/dev/null &
  W=$!
  "$SIGNNAV" -q sim-robot --localhost-only --reliable --frames "$FRAMES" --rate-hz 10 \
    --wait-for-subscriber-s 30 --map maps/hospital.geojson --start 8 > /dev/null 2>&1
  wait $W
  cat "$OUT"
  rm -f "$OUT"
}
echo "bare subscriber:"
run 51
echo "subscriber + OCR trigger on every frame:"
run 52 --trigger --map maps/hospital.geojson
' | python3 scripts/ros_bench_table.py "$FRAMES"
