#!/usr/bin/env bash
# The real-time budget, measured: the sign trigger on a rendered 640x480 walk
# (`signnav trigger-bench`, RUNS runs, medians of their frames per second and latency
# percentiles; with the camera stream's recognition budget and without it) and belief
# updates at scale (`signnav bench --belief-timing`: a 10,000-node grid and a generated
# 5,000-junction, 4-level building of 7,545 route nodes). Prints markdown tables
# stamped with the commit.
#
#   bash scripts/realtime_budget.sh [RUNS] [BASELINE_BINARY]
#
# BASELINE_BINARY (a `signnav` built from another commit) adds its rows, measured in the
# same run, for a before/after on the same machine. Needs the OCR models
# (scripts/fetch_models.sh). About 2 minutes on 2 cores with 3 runs.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-3}"
baseline="${2:-}"
commit="$(git rev-parse --short HEAD)$(git diff --quiet || echo '+changes')"
cargo build --release --quiet
bin=target/release/signnav
export SIGNNAV_MODELS="${SIGNNAV_MODELS:-$PWD/.cache/models}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$bin" map generate --junctions 5000 --levels 4 --seed 3 --out "$out/building.geojson" -q
measure() { # label run binary [trigger-bench flags...]
  local label="$1" r="$2" b="$3"
  shift 3
  echo "run $r of $runs: $label ..." >&2
  "$b" -q bench --maps "$out/building.geojson" --belief-timing 10000 > "$out/belief_${label}_$r.txt"
  "$b" -q trigger-bench --frames 200 --out "$out/trigger_${label}_$r.json" "$@"
}
# Interleaved, so a busy spell of a shared machine falls on every row alike.
for r in $(seq 1 "$runs"); do
  measure this "$r" "$bin"
  measure this-unbudgeted "$r" "$bin" --max-strip-px 0
  if [ -n "$baseline" ]; then
    measure baseline "$r" "$baseline"
  fi
done
python3 - "$commit" "$runs" "$out" "$baseline" <<'PY'
import glob, json, os, statistics, sys
commit, runs, out, baseline = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
labels = ["this", "this-unbudgeted"] + (["baseline"] if baseline else [])
name = {"this": f"`{commit}`, stream budget", "this-unbudgeted": f"`{commit}`, no budget",
        "baseline": f"baseline `{os.path.basename(baseline)}`"}
print(f"Measured on commit `{commit}` (`bash scripts/realtime_budget.sh {runs}"
      f"{' BASELINE' if baseline else ''}`), this machine, release build; medians of {runs} runs.")
print()
print("| trigger (200 rendered 640x480 frames) | frames/s | p50 ms | p90 ms | p99 ms | detection p50 / p99 ms | recognition p99 ms | regions read | left for a later frame | frames fired |")
print("|---|---|---|---|---|---|---|---|---|---|")
for label in labels:
    files = sorted(glob.glob(f"{out}/trigger_{label}_*.json"))
    t = [json.load(open(f))["trigger"] for f in files]
    med = lambda f: statistics.median(f(x) for x in t)
    print(f"| {name[label]} | {med(lambda x: x['fps']):.1f} | {med(lambda x: x['latency_ms']['p50']):.1f} "
          f"| {med(lambda x: x['latency_ms']['p90']):.1f} | {med(lambda x: x['latency_ms']['p99']):.1f} "
          f"| {med(lambda x: x['detection_ms']['p50']):.1f} / {med(lambda x: x['detection_ms']['p99']):.1f} "
          f"| {med(lambda x: x['recognition_ms']['p99']):.1f} | {med(lambda x: x['regions_recognized']):.0f} "
          f"| {med(lambda x: x.get('regions_deferred', 0)):.0f} | {med(lambda x: x['fired']):.0f} |")
print()
print("| belief update, ms: median (p90) of 20 updates, median of the runs | route nodes | hypotheses | motion | openings | sign |")
print("|---|---|---|---|---|---|")
def belief_rows(path):
    rows = {}
    for line in open(path).read().splitlines()[1:]:
        cells = line.split()
        if len(cells) == 9:  # map, nodes, hypotheses, then median and p90 of each update
            rows[cells[0]] = cells[1:3] + [float(c) for c in cells[3:]]
        elif len(cells) == 7:  # an older binary: medians, and the sign's p90
            c = [float(x) for x in cells[3:]]
            rows[cells[0]] = cells[1:3] + [c[0], None, c[1], None, c[2], c[3]]
    return rows
for label in [l for l in labels if l != "this-unbudgeted"]:
    runs_rows = [belief_rows(f) for f in sorted(glob.glob(f"{out}/belief_{label}_*.txt"))]
    for plan in runs_rows[0]:
        cols = [[r[plan][i] for r in runs_rows] for i in range(2, 8)]
        med = [None if None in c else statistics.median(c) for c in cols]
        cell = lambda m, p: f"{m:.1f}" + (f" ({p:.1f})" if p is not None else "")
        nodes, hyps = runs_rows[0][plan][:2]
        who = f"`{commit}`" if label == "this" else name[label]
        print(f"| {who}: {plan} | {nodes} | {hyps} | {cell(med[0], med[1])} "
              f"| {cell(med[2], med[3])} | {cell(med[4], med[5])} |")
PY
