#!/usr/bin/env bash
# The robustness matrix: success / SPL / false arrivals of each strategy on generated
# buildings, under each signage fault (10/30/50 % of boards or cues) and each robot fault.
# Usage: bash scripts/robustness_matrix.sh [BUILDINGS] [SEED]
#   BUILDINGS generated buildings per cell, 3 episodes each (default 70: 210 episodes);
#   SEED      first building seed (default 90000, a range no tuning looked at).
# Writes the markdown table to docs/robustness.md and prints it. 8-20 minutes on 2
# cores with the defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILDINGS="${1:-70}"
SEED="${2:-90000}"
SIGNNAV="${SIGNNAV:-target/release/signnav}"
if [ ! -x "$SIGNNAV" ]; then
  cargo build --release
fi
OUT=docs/robustness.md
run_row() {
  local label="$1"; shift
  local line="| $label |"
  local table
  table=$("$SIGNNAV" -q bench --generated "$BUILDINGS" --per-building 3 --seed "$SEED" \
    --strategy signs --strategy mapless --strategy explore "$@")
  for strategy in signs mapless explore; do
    # The overall row of the generated bench: map "generated".
    local cell
    cell=$(echo "$table" | awk -v s="$strategy" '$1 == "generated" && $2 == s {
      printf "%.3f / %.3f / %d", $5, $6, $13 }')
    line="$line $cell |"
  done
  echo "$line"
}
{
  echo "Robustness matrix: $BUILDINGS generated buildings x 3 episodes per cell (seeds"
  echo "$SEED..$((SEED + BUILDINGS - 1))), noisy sensors and perception. Cells: success / SPL /"
  echo "false arrivals (declared arrival where the goal is not). Regenerate with"
  echo "\`bash scripts/robustness_matrix.sh\`."
  echo
  echo "| fault | signs | mapless | explore |"
  echo "| --- | --- | --- | --- |"
} > "$OUT.tmp"
run_row "none" >> "$OUT.tmp"
for fault in remove-signs wrong-cues stale-names swap-cues phantom-places contradictory occluded; do
  for share in 0.1 0.3 0.5; do
    run_row "$fault $share" "--$fault" "$share" >> "$OUT.tmp"
  done
done
for fault in blocked-corridor stall motion-abort parser-outage camera-outage odometry-slip; do
  run_row "$fault" --fault "$fault" >> "$OUT.tmp"
done
mv "$OUT.tmp" "$OUT"
cat "$OUT"
