#!/usr/bin/env bash
# Score arm NAME's checkpoints at steps 1000-4000 and then every 2000 steps as they appear, into
# track/NAME-STEP/ (the resolution study's score.sh, nice 5), until the run has ended.   track.sh NAME RUNS
set -uo pipefail
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../track_arm.sh" "$st" "${1:?NAME}" "${2:?RUNS}"
