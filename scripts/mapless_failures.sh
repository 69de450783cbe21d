#!/usr/bin/env bash
# Why `mapless` missions fail: runs `bench --generated` with `mapless` (and `sign-bound`,
# perfect reading), then reruns every failed episode of one of them as a `mission` with
# its report and prints, a line each, the building, goal, start and seeds, the failure
# class, whether a board it read named the goal, and the three choices it made most in the
# second half of its time (a shuttle between two boards shows as a cue and "heading back"
# taking turns). Then the counts of those choices over all failures. This is how the
# classes fixed in session 24 were found; read the events of one line with the printed
# `signnav mission` command.
#
#   bash scripts/mapless_failures.sh [BUILDINGS] [SEED] [ideal|noisy] [MAX_FAILURES]
#
# Defaults: 30 buildings from seed 700000 (the development range), the `sign-bound` runs
# (ideal), at most 60 failures rerun. About a minute on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
buildings="${1:-30}"
seed="${2:-700000}"
sensors="${3:-ideal}"
most="${4:-60}"
case "$sensors" in ideal | noisy) ;; *)
  echo "sensors must be ideal (sign-bound) or noisy (mapless), not $sensors" >&2
  exit 2
  ;;
esac
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/signnav"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "bench: $buildings buildings from seed $seed ..." >&2
"$bin" bench --generated "$buildings" --seed "$seed" --per-building 3 \
  --strategy mapless --no-boards-worth --out "$out/bench.json" -q >/dev/null

python3 - "$bin" "$out" "$sensors" "$most" <<'EOF'
import collections, json, os, subprocess, sys
bin_, out, sensors, most = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
runs = json.load(open(os.path.join(out, "bench.json")))["runs"]
failed = [r for r in runs if r["sensors"] == sensors and not r["report"]["success"]][:most]
perception = ["--sensors", "ideal", "--perception", "oracle"] if sensors == "ideal" \
    else ["--sensors", "noisy", "--perception", "noisy"]
totals = collections.Counter()
print(f"{len(failed)} failed {'sign-bound' if sensors == 'ideal' else 'mapless'} episodes rerun")
for run in failed:
    rep, building = run["report"], run["building_seed"]
    plan = os.path.join(out, f"b{building}.geojson")
    if not os.path.exists(plan):
        subprocess.run([bin_, "-q", "map", "generate", "--mixed", "--seed", str(building),
                        "--out", plan], check=True, timeout=300)
    report = os.path.join(out, "mission.json")
    args = ["--goal", rep["goal"], "--start", str(rep["start_node"]), "--seed", str(rep["seed"]),
            "--strategy", "mapless", *perception, "--max-time-s", str(rep["sim_time_s"])]
    subprocess.run([bin_, "mission", "--map", plan, *args, "--report", report, "--quiet"],
                   capture_output=True, timeout=600)
    mission = json.load(open(report))
    half = mission["sim_time_s"] / 2
    late = collections.Counter()
    for e in mission["events"]:
        if e["kind"] == "goal_chosen" and e["t_s"] > half:
            why = e["detail"].split(": ", 1)[-1]
            late["a board's cue" if why.startswith("cue ") else why] += 1
    named = any(e["kind"] == "goal_cue" and "to the goal" in e["detail"]
                for e in mission["events"])
    totals.update(late)
    print(f"building {building} ({run['junctions']} j, {run['density']}) goal {rep['goal']!r}: "
          f"{run['failure']}, goal {'signed' if named else 'never signed'}; "
          + "; ".join(f"{why} x{n}" for why, n in late.most_common(3)))
    print(f"  signnav map generate --mixed --seed {building} --out b.geojson && "
          f"signnav mission --map b.geojson " + " ".join(
              f"'{a}'" if " " in a else a for a in args))
print("choices in the second half of the failed missions, all together:")
for why, n in totals.most_common():
    print(f"  {n:5d}  {why}")
EOF
