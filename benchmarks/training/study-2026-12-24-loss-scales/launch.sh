#!/usr/bin/env bash
# The resolution study's l256 arm again with the loss on the DispNet's two finest scales only
# (--loss-scales 2), everything else as that arm: the same drives, init, seed, options; one thread
# at nice 2, for BUDGET_MIN minutes (default 45).   Usage: launch.sh DATA RUNS
# (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" ls2 "${BUDGET_MIN:-45}" "${1:?DATA}" "${2:?RUNS}" --loss-scales 2
