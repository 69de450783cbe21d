#!/usr/bin/env bash
# The navigation table of the README: every map in maps/ and the NUS campus graph (with
# boards placed by `map signage`), noisy and ideal simulated sensors, every strategy.
# Usage: bash scripts/bench_boundary.sh [EPISODES] [OUT_DIR]   (defaults: 500, target/bench)
set -euo pipefail
cd "$(dirname "$0")/.."
episodes="${1:-500}"
out="${2:-target/bench}"
mkdir -p "$out/maps"
# The dev profile of this crate is optimised (Cargo.toml), so no release build is needed.
cargo build --quiet
bin=target/debug/signnav
cp maps/*.geojson "$out/maps/"
"$bin" -q map signage fixtures/nus_navgraph.geojson --out "$out/maps/nus_signed.geojson"
"$bin" bench --maps "$out/maps" --episodes "$episodes" --seed 0 \
  --sensors noisy --sensors ideal --out "$out/bench.json" | tee "$out/bench.txt"
python3 - "$out/bench.json" <<'PY'
import json, sys
runs = json.load(open(sys.argv[1]))["summaries"]
print()
print("| map | strategy | sensors | success | SPL | loc.after | ok<=2sig | wrong | timecap |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
fmt = lambda v, d=3: "-" if v is None else f"{v:.{d}f}"
for s in runs:
    print(f"| {s['map']} | {s['strategy']} | {s['sensors']} | {s['success_rate']:.3f} | {s['mean_spl']:.3f} | "
          f"{fmt(s['localized_after_signs_median'], 1)} | {fmt(s['correct_after_two_signs_rate'])} | "
          f"{s['wrong_localization_rate']:.3f} | {s['time_capped_rate']:.3f} |")
PY
