#!/usr/bin/env bash
# How signing and checking a building grow with its size: `map generate` (which places
# every board with `map signage`'s rules) and `map check` (which loads the plan and checks
# every cue against the graph) on one-level grid buildings of 500 to 5,000 junctions,
# wall seconds, median of three runs each. Prints a markdown table stamped with the
# commit; about two minutes on 2 cores.
#
#   bash scripts/signage_scaling.sh [SIZES...]
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(500 1000 2000 5000)
commit="$(git rev-parse --short HEAD)$(git diff --quiet || echo '+changes')"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/signnav"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# Median wall seconds of three runs of a command.
median3() {
  local times=()
  for _ in 1 2 3; do
    local start end
    start=$(date +%s.%N)
    "$@" >/dev/null
    end=$(date +%s.%N)
    times+=("$(echo "$end - $start" | bc)")
  done
  printf '%s\n' "${times[@]}" | sort -n | sed -n 2p
}

echo "| junctions | nodes | places | boards | map generate s | map check s |"
echo "| ---: | ---: | ---: | ---: | ---: | ---: |"
for n in "${sizes[@]}"; do
  plan="$out/g$n.geojson"
  gen=$(median3 "$bin" map generate --junctions "$n" --seed 3 --out "$plan" -q)
  check=$(median3 "$bin" map check "$plan")
  summary=$("$bin" map check --json "$plan")
  read -r nodes places signs < <(echo "$summary" | python3 -c \
    'import json,sys; s=json.load(sys.stdin); print(s["nodes"], s["places"], s["signs"])')
  printf '| %s | %s | %s | %s | %.2f | %.2f |\n' "$n" "$nodes" "$places" "$signs" "$gen" "$check"
done
echo
echo "Commit $commit, seed 3, grid layout, medians of 3 runs."
