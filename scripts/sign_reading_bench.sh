#!/usr/bin/env bash
# Offline sign reading on a generated sign set: the paper's recognition metrics
# (`eval recognition`), signs fully right per layout / arrow form / typeface / colours /
# camera effect (`signs report`), and read time per crop, with no network.
# Usage: bash scripts/sign_reading_bench.sh [COUNT] [SEED]
#   COUNT signs (default 500); SEED the set's seed (default 2027, a set no tuning looked
#   at: the reader was tuned on seeds 7 and 8).
# Writes docs/sign_reading.md and prints it. About 4 minutes on 2 cores with the defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
COUNT="${1:-500}"
SEED="${2:-2027}"
SIGNNAV="${SIGNNAV:-target/release/signnav}"
if [ ! -x "$SIGNNAV" ]; then
  cargo build --release
fi
bash scripts/fetch_models.sh >&2
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
"$SIGNNAV" -q signs generate --count "$COUNT" --seed "$SEED" --out "$WORK/set"
"$SIGNNAV" read "$WORK/set/crops" --out "$WORK/pred.json" 2> "$WORK/read.log"
timing=$(grep "read time median" "$WORK/read.log" || echo "(no timing)")
OUT=docs/sign_reading.md
{
  echo "Offline sign reading (\`signnav read\`: PP-OCRv6 tiny text, arrows and pictograms by"
  echo "shape, layout rules) on $COUNT generated signs (seed $SEED; the reader was tuned on"
  echo "seeds 7 and 8 only), no network. Regenerate with \`bash scripts/sign_reading_bench.sh\`."
  echo
  echo "Speed, one crop at a time on this machine: ${timing#*; }"
  echo
  echo '```'
  "$SIGNNAV" eval recognition --gt "$WORK/set/gt_annotation.json" --pred "$WORK/pred.json" 2>/dev/null
  echo '```'
  echo
  "$SIGNNAV" signs report "$WORK/set" --pred "$WORK/pred.json"
  echo
  echo "Read from afar: the same crops shrunk to a long side of 300 and 200 px before"
  echo "reading (\`read --shrink-to-px\`; a 1280 px camera sees a board about 300 px wide"
  echo "from its reading viewpoint 2.7 m away). The reader scales crops under 480 px up"
  echo "to 600 px before it reads them."
  echo
  echo "| long side | signs fully right | direction accuracy on places read right |"
  echo "|---:|---:|---:|"
  for px in 300 200; do
    "$SIGNNAV" -q read "$WORK/set/crops" --shrink-to-px "$px" --out "$WORK/pred_$px.json"
    "$SIGNNAV" signs report "$WORK/set" --pred "$WORK/pred_$px.json" > "$WORK/report_$px.md"
    right=$(grep -m1 "^Signs fully right" "$WORK/report_$px.md" | sed 's/.*: //')
    dirs=$(grep -m1 "^Direction accuracy" "$WORK/report_$px.md" | sed 's/.*: //')
    echo "| $px px | $right | $dirs |"
  done
} > "$OUT"
cat "$OUT"
