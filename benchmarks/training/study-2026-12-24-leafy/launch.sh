#!/usr/bin/env bash
# The resolution study's l256 arm again, from the bundled model (the tall-hedges study's step 12000),
# on DATA: its 40 drives with the residential ones rendered under train-leafy (tall hedges in every
# residential street, half behind low garden walls); one thread at nice 2, for BUDGET_MIN minutes
# (default 80).   Usage: launch.sh DATA RUNS   (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" leafy "${BUDGET_MIN:-80}" "${1:?DATA}" "${2:?RUNS}"
