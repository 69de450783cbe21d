#!/usr/bin/env bash
# The lean build (`--no-default-features`: no ONNX Runtime, no HTTP, no plotting) lints
# clean, runs a noisy-perception mission and a small bench, and refuses what it left out
# with the feature to build in (exit 2). Run by scripts/test.sh after the tests: it builds
# target/debug/signnav without the default features.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo clippy --no-default-features -- -D warnings
cargo build --no-default-features --bin signnav
S=target/debug/signnav
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$S" -q map check maps/hospital.geojson
"$S" -q mission --map maps/hospital.geojson --goal "Tower B" --perception noisy --report "$T/report.json"
grep -q '"success": true' "$T/report.json"
"$S" -q bench --generated 2 --per-building 1 --seed 5 --strategy signs > "$T/bench.txt"
grep -q '^generated' "$T/bench.txt"
refused() {
  local feature="$1"; shift
  local rc=0
  "$S" "$@" > /dev/null 2> "$T/err" || rc=$?
  if [ "$rc" -ne 2 ] || ! grep -q "\`$feature\`\|$feature feature" "$T/err"; then
    echo "lean build: \`signnav $*\` exited $rc, wanted 2 naming $feature:" >&2
    cat "$T/err" >&2
    exit 1
  fi
}
refused onnx ocr maps/hospital.geojson
refused onnx mission --map maps/hospital.geojson --goal "Tower B" --perception offline
refused onnx mission --map maps/hospital.geojson --goal "Tower B" --perception rendered --parser noisy
refused vlm mission --map maps/hospital.geojson --goal "Tower B" --perception vlm --endpoint http://127.0.0.1:9/v1
refused plots mission --map maps/hospital.geojson --goal "Tower B" --render "$T/m.svg"
refused plots bench --generated 2 --plot "$T/b.svg"
refused vlm parse x.png
refused ros ros mission --goal "Tower B"
# The hidden robot subcommands are named in --help, with the feature that brings them.
"$S" --help | grep -q 'needs the `ros` feature' || { echo "lean build: --help does not say ros needs its feature" >&2; exit 1; }
# A run written as MCAP needs no heavy feature.
"$S" -q mission --map maps/hospital.geojson --goal "Tower B" --mcap "$T/run.mcap"
[ -s "$T/run.mcap" ]
echo "lean build: ok"
