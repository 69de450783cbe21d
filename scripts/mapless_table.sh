#!/usr/bin/env bash
# Without a floor plan: `mapless` (signs only) beside the signage bound (`sign-bound`:
# mapless with perfect reading and ideal sensors, so a miss it shares is the signage's)
# and `explore` (no signs), by building size and by sign density, with the failure
# classes (goal never signed, chain broken, livelock, time cap, dead end, wrong
# arrival); then the three fixture maps. Generated buildings of a seed range nobody tuned
# on, default sensing. Prints a markdown table stamped with the commit.
#
#   bash scripts/mapless_table.sh [BUILDINGS] [SEED] [EPISODES_PER_MAP]
#
# Defaults: 100 generated buildings from seed 930000, 3 episodes each (300 episodes), and
# 100 episodes on each fixture map. About 3 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
buildings="${1:-100}"
seed="${2:-930000}"
episodes="${3:-100}"
# The commit the numbers are of, taken before the build.
commit="$(git rev-parse --short HEAD)$(git diff --quiet || echo '+changes')"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/signnav"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "generated: $buildings buildings from seed $seed ..." >&2
"$bin" bench --generated "$buildings" --seed "$seed" --per-building 3 \
  --strategy mapless --strategy explore --no-boards-worth \
  --out "$out/generated.json" -q >/dev/null
echo "fixture maps: $episodes episodes each ..." >&2
"$bin" bench --maps maps --episodes "$episodes" --seed "$seed" \
  --strategy mapless --strategy explore --no-boards-worth \
  --out "$out/maps.json" -q >/dev/null

python3 - "$out/generated.json" "$out/maps.json" "$commit" "$buildings" "$seed" "$episodes" <<'EOF'
import collections, json, sys
gen, maps, commit, buildings, seed, episodes = sys.argv[1:7]
last = int(seed) + int(buildings) - 1
print(f"Without a floor plan, commit `{commit}` (`bash scripts/mapless_table.sh {buildings} {seed} {episodes}`): "
      f"generated buildings, seeds {seed}-{last}, 3 episodes each; fixture maps {episodes} "
      f"episodes each (seed {seed}); noisy perception and sensors but for `sign-bound`.")
print()
print("| map | strategy | episodes | success | SPL | signs | false |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for path in (gen, maps):
    for s in json.load(open(path))["summaries"]:
        print(f"| {s['map']} | {s['strategy']} | {s['episodes']} | {s['success_rate']:.3f} | "
              f"{s['mean_spl']:.3f} | {s['mean_signs_read']:.2f} | {s['false_arrivals']} |")
print()
print("Failures by class on the generated buildings (a rerun command for each: `signnav bench "
      f"--generated {buildings} --seed {seed} --strategy mapless` prints one):")
print()
classes = collections.defaultdict(collections.Counter)
for r in json.load(open(gen))["runs"]:
    if r["failure"]:
        classes[r["strategy"]][r["failure"]] += 1
names = sorted({c for counts in classes.values() for c in counts})
print("| strategy | " + " | ".join(n.replace("_", " ") for n in names) + " |")
print("| --- | " + " | ".join("---" for _ in names) + " |")
for strategy, counts in sorted(classes.items()):
    print(f"| {strategy} | " + " | ".join(str(counts.get(n, 0)) for n in names) + " |")
EOF
