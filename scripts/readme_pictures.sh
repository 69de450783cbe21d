#!/usr/bin/env bash
# The README's pictures, from the commands the README shows: the default mission's
# picture and belief (docs/mission.png, docs/belief.png). About ten seconds.
#
#   bash scripts/readme_pictures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/signnav"
"$bin" mission --goal "Tower B" --render docs/mission.png --render-belief docs/belief.png
echo "wrote docs/mission.png and docs/belief.png on $(git rev-parse --short HEAD)" >&2
