#!/usr/bin/env bash
# What the boards are worth: `signs` with the boards and with every board taken down, on
# the same episodes, beside `mapless`, `explore` and `oracle`, with the default sensing
# (plates only on rooms and only in view, junctions driven through unnoticed, a trigger
# that misses). Generated buildings of a seed range nobody tuned on, the three fixture
# maps and the NUS campus graph (boards placed by `map signage`). Prints a markdown table
# stamped with the commit.
#
#   bash scripts/boards_worth.sh [BUILDINGS] [SEED] [EPISODES_PER_MAP]
#
# Defaults: 100 generated buildings from seed 910000, 3 episodes each (300 episodes),
# and 100 episodes on each fixture map; then the generated episodes again with no plates
# and with degraded openings. About 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
buildings="${1:-100}"
seed="${2:-910000}"
episodes="${3:-100}"
# The commit the numbers are of, taken before the build (edits made while it runs do not
# count).
commit="$(git rev-parse --short HEAD)$(git diff --quiet || echo '+changes')"
cargo build --release --quiet
bin=target/release/signnav
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

"$bin" map signage fixtures/nus_navgraph.geojson --out "$out/nus_soc_navgraph.geojson" -q
mkdir -p "$out/maps"
cp maps/*.geojson "$out/nus_soc_navgraph.geojson" "$out/maps/"

echo "generated: $buildings buildings from seed $seed ..." >&2
"$bin" bench --generated "$buildings" --seed "$seed" --per-building 3 \
  --strategy signs --strategy mapless --strategy explore --strategy oracle \
  --out "$out/generated.json" -q >/dev/null
echo "fixture maps: $episodes episodes each ..." >&2
"$bin" bench --maps "$out/maps" --episodes "$episodes" --seed "$seed" \
  --strategy signs --strategy mapless --strategy explore --strategy oracle \
  --out "$out/maps.json" -q >/dev/null

# What else localizes the robot: the same generated episodes with no plates at all, and
# with the corridor openings far worse than the laser gives (25 % missed, 10 % false).
echo "generated, plates off ..." >&2
"$bin" bench --generated "$buildings" --seed "$seed" --per-building 3 --strategy signs \
  --plates off --out "$out/plates_off.json" -q >/dev/null
echo "generated, openings degraded ..." >&2
"$bin" bench --generated "$buildings" --seed "$seed" --per-building 3 --strategy signs \
  --opening-miss 0.25 --opening-spurious 0.1 --out "$out/openings_bad.json" -q >/dev/null

python3 - "$out/generated.json" "$out/maps.json" "$commit" "$buildings" "$seed" "$episodes" \
  "$out/plates_off.json" "$out/openings_bad.json" <<'EOF'
import json, sys
gen, maps, commit, buildings, seed, episodes = sys.argv[1:7]
print(f"Boards' worth on commit `{commit}` (`bash scripts/boards_worth.sh {buildings} {seed} {episodes}`): "
      f"generated buildings, seeds {seed}-{int(seed) + int(buildings) - 1}, 3 episodes each; "
      f"fixture maps and the NUS graph, {episodes} episodes each (seed {seed}); noisy perception "
      "and the default sensors.")
print()
print("| map | strategy | episodes | success | SPL | signs | false |")
print("| --- | --- | --- | --- | --- | --- | --- |")
worths = []
for path, rows in ((gen, None), (maps, None)):
    data = json.load(open(path))
    for s in data["summaries"]:
        if path == gen and s["map"] not in ("generated", "gen 10-40 j", "gen 41-300 j", "gen 301-2000 j"):
            continue
        print(f"| {s['map']} | {s['strategy']} | {s['episodes']} | {s['success_rate']:.3f} | "
              f"{s['mean_spl']:.3f} | {s['mean_signs_read']:.2f} | {s['false_arrivals']} |")
    worths += [w for w in data.get("boards_worth", [])
               if path == maps or w["map"] in ("generated", "gen 10-40 j", "gen 41-300 j", "gen 301-2000 j")]
print()
for label, path in (("plates off", sys.argv[7]), ("openings 25 % missed, 10 % false", sys.argv[8])):
    for w in json.load(open(path)).get("boards_worth", []):
        if w["map"] == "generated":
            worths.append(dict(w, map=f"generated, {label}"))
# What first localized `signs` (report field `localized_by`), per map or size row.
def rows_of(size):
    if size is None or size == "generated":
        return lambda r: True
    return lambda r: r.get("size") == size
localized = {}
gen_runs = json.load(open(gen))["runs"]
for row in ("generated", "gen 10-40 j", "gen 41-300 j", "gen 301-2000 j"):
    keep = rows_of(row)
    localized[row] = [r["report"].get("localized_by") for r in gen_runs
                      if r["strategy"] == "signs" and keep(r)]
for run in json.load(open(maps))["runs"]:
    if run["summary"]["strategy"] == "signs":
        localized[run["summary"]["map"]] = [e.get("localized_by") for e in run["episodes"]]
def by(row):
    got = localized.get(row, [])
    return " / ".join(str(sum(1 for b in got if b == k)) for k in ("boards", "plates", "junctions"))
# The most the boards could be worth on a row: `oracle` (the true pose and the plan's
# shortest way from the start) less `signs` without boards. A robot that reads boards
# perfectly still cannot beat the oracle, so where this headroom is under 0.15 no
# reading of boards reaches a worth of 0.15; the last column says how much of it they take.
oracle = {}
for path in (gen, maps):
    for s in json.load(open(path))["summaries"]:
        if s["strategy"] == "oracle":
            oracle[s["map"]] = s["mean_spl"]
print("| map | SPL with boards | SPL without | boards' worth (SPL) | oracle SPL | most boards could add | share of it taken | success with | without | signs | localized by boards / plates / junctions |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for w in worths:
    o = oracle.get(w["map"])
    if o is None:
        bound = "- | - | -"
    else:
        headroom = o - w["spl_without"]
        taken = f"{w['spl_worth'] / headroom:.0%}" if headroom > 0.005 else "-"
        bound = f"{o:.3f} | {headroom:+.3f} | {taken}"
    print(f"| {w['map']} | {w['spl_with']:.3f} | {w['spl_without']:.3f} | {w['spl_worth']:+.3f} | {bound} | "
          f"{w['success_with']:.3f} | {w['success_without']:.3f} | {w['boards_read_per_mission']:.2f} | {by(w['map']) if w['map'] in localized else '-'} |")
EOF
