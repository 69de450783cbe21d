#!/usr/bin/env bash
# Your own building, measured: each OpenStreetMap file given (default: the development
# files in fixtures/osm) imported with `signnav map import`, signed with `map signage`,
# then benchmarked (`signs` with and without boards, and `oracle`) on random starts and
# goals across its floors. Prints a markdown table stamped with the commit.
#
#   bash scripts/osm_import_table.sh [EPISODES] [FILE.osm|FILE.osm.pbf ...]
#
# Defaults: 100 episodes a building, seed 0, noisy perception and the default sensors.
# About 2 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
episodes="${1:-100}"
shift || true
files=("$@")
if [ ${#files[@]} -eq 0 ]; then
  files=(fixtures/osm/tu_dresden_apb.osm fixtures/osm/tu_dresden_apb.osm.pbf fixtures/osm/darmstadt_hbf.osm)
fi
commit="$(git rev-parse --short HEAD)$(git diff --quiet || echo '+changes')"
cargo build --release --quiet
bin=target/release/signnav
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
i=0
for f in "${files[@]}"; do
  i=$((i + 1))
  echo "importing $f ..." >&2
  "$bin" map import "$f" --out "$out/plan_$i.geojson" --json > "$out/import_$i.json"
  "$bin" map signage "$out/plan_$i.geojson" --out "$out/signed_$i.geojson" -q
  "$bin" bench --maps "$out/signed_$i.geojson" --episodes "$episodes" --seed 0 \
    --strategy signs --strategy oracle --out "$out/bench_$i.json" -q > /dev/null
done
python3 - "$commit" "$episodes" "$out" "${files[@]}" <<'PY'
import json, os, sys
commit, episodes, out = sys.argv[1:4]
files = sys.argv[4:]
print(f"Imported on commit `{commit}` (`bash scripts/osm_import_table.sh {episodes}`): "
      f"{episodes} random start/goal episodes a building (seed 0), noisy perception, default sensors.")
print()
print("| file | levels | places | rooms | route nodes | lifts / stairs | named rooms reachable from the main entrance | import s | signs SR | signs SPL | no boards SR | oracle SR |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for i, f in enumerate(files, 1):
    rep = json.load(open(os.path.join(out, f"import_{i}.json")))
    bench = json.load(open(os.path.join(out, f"bench_{i}.json")))
    rows = {s["strategy"]: s for s in bench["summaries"]}
    reach = rep.get("named_rooms_reachable")
    reach = "-" if reach is None else f"{100 * reach:.1f} %"
    cell = lambda k, field: f"{rows[k][field]:.3f}" if k in rows else "-"
    print(f"| `{os.path.basename(f)}` | {rep['levels']} | {rep['places']} | {rep['rooms']} | {rep['route_nodes']} | "
          f"{rep['lifts']} / {rep['staircases']} | {reach} | {rep['import_s']:.2f} | {cell('signs', 'success_rate')} | "
          f"{cell('signs', 'mean_spl')} | {cell('no-boards', 'success_rate')} | {cell('oracle', 'success_rate')} |")
PY
