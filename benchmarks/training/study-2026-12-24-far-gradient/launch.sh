#!/usr/bin/env bash
# The resolution study's l256 arm again with each far pixel's disparity gradient raised
# (--far-gradient-gain 8), everything else as that arm: the same drives, init, seed, options; one
# thread at nice 2, for BUDGET_MIN minutes (default 135).   Usage: launch.sh DATA RUNS
# (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" fg8 "${BUDGET_MIN:-135}" "${1:?DATA}" "${2:?RUNS}" --far-gradient-gain 8
