#!/usr/bin/env bash
# The offline reader on real sign crops: `signnav read` over a set's crops, scored cue by
# cue by crop width (`eval cues`) and by the paper's sign metrics (`eval recognition`),
# with the read time per crop; then each crop fused with the views before it of its
# board. Any set laid out the same way works: SET/crops/*.jpg|png and
# SET/gt_annotation.json in the paper's annotation format.
# Usage: bash scripts/real_signs_bench.sh [SET] [OUT]
#   SET defaults to fixtures/real_signs (the development set: the reader was tuned on it);
#   OUT (default docs/real_signs.md) gets the tables with the commit they were made on.
# Under a minute on 2 cores for the development set.
set -euo pipefail
cd "$(dirname "$0")/.."
SET="${1:-fixtures/real_signs}"
OUT="${2:-docs/real_signs.md}"
SIGNNAV="${SIGNNAV:-target/release/signnav}"
if [ ! -d "$SET/crops" ] || [ ! -f "$SET/gt_annotation.json" ]; then
  echo "$SET needs crops/ and gt_annotation.json" >&2
  exit 2
fi
if [ ! -x "$SIGNNAV" ]; then
  cargo build --release
fi
bash scripts/fetch_models.sh >&2
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
"$SIGNNAV" read "$SET/crops" --out "$WORK/pred.json" 2> "$WORK/read.log"
timing=$(grep "read time median" "$WORK/read.log" || echo "(no timing)")
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | head -c1)
[ -n "$dirty" ] && commit="$commit (with uncommitted changes)"
{
  echo "Offline sign reading (\`signnav read\`) on the real crops of \`$SET\`, scored cue by"
  echo "cue (text right: the paper's exact rule, upper case and spaces removed; direction:"
  echo "the label). Commit $commit; regenerate with \`bash scripts/real_signs_bench.sh\`."
  echo
  echo "Speed, one crop at a time on this machine: ${timing#*; }"
  echo
  "$SIGNNAV" eval cues --gt "$SET/gt_annotation.json" --pred "$WORK/pred.json" --images "$SET/crops"
  echo
  echo "Each crop read fused with the crops before it of the same board (\`read --fuse-views 5\`:"
  echo "the views a robot has of a board it tracks as it drives up to it; lines voted on by"
  echo "place and spelling, weighted by crop width and confidence):"
  echo
  "$SIGNNAV" read "$SET/crops" --fuse-views 5 --out "$WORK/fused.json" 2> /dev/null
  "$SIGNNAV" eval cues --gt "$SET/gt_annotation.json" --pred "$WORK/fused.json" --images "$SET/crops"
  echo
  echo "The paper's sign metrics on the single-view readings (\`eval recognition\`):"
  echo
  echo '```'
  "$SIGNNAV" eval recognition --gt "$SET/gt_annotation.json" --pred "$WORK/pred.json" --symbol-sim charset 2> /dev/null
  echo '```'
} > "$OUT"
cat "$OUT"
