#!/usr/bin/env bash
# The independent MCAP reader the MCAP tests check signnav's files with: the `mcap`
# package and `mcap-ros2-support` (which decodes ROS 2 CDR messages from the schemas a file
# carries, as Foxglove does), pure-Python wheels from PyPI in a private venv
# (.cache/venv-mcap, git-ignored). When pip cannot install them, writes the reason to
# .cache/venv-mcap.unavailable: tests/mcap_files.rs then fails with it (unless
# SIGNNAV_ALLOW_SKIP=1, when it says "skipped").
set -uo pipefail
cd "$(dirname "$0")/.."
VENV=.cache/venv-mcap
MARK=.cache/venv-mcap.unavailable
PACKAGES=(mcap==1.6.0 mcap-ros2-support==0.6.0 zstandard==0.26.0 lz4==4.4.5)
probe() {
  "$VENV/bin/python" -c "import mcap.reader, mcap_ros2.decoder, zstandard" 2>/dev/null
}
mkdir -p .cache
if [ -x "$VENV/bin/python" ] && probe; then
  rm -f "$MARK"
  exit 0
fi
echo "installing the MCAP reader (${PACKAGES[*]}) into $VENV" >&2
log=$(mktemp)
if python3 -m venv "$VENV" >"$log" 2>&1 \
  && "$VENV/bin/pip" install --disable-pip-version-check -q "${PACKAGES[@]}" >>"$log" 2>&1 \
  && probe; then
  rm -f "$MARK" "$log"
  exit 0
fi
{
  echo "pip could not install the MCAP reader (${PACKAGES[*]}):"
  tail -n 5 "$log"
} >"$MARK"
rm -f "$log"
echo "warning: $(head -n 1 "$MARK") -- tests/mcap_files.rs will fail" >&2
exit 0
