#!/usr/bin/env bash
# The resolution study's l256 arm again on DATA: its 40 drives with the close ones rendered under
# train-tall (tall hedges), everything else as that arm: the same snippets, init, seed, options;
# one thread at nice 2, for BUDGET_MIN minutes (default 100).   Usage: launch.sh DATA RUNS
# (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" tall "${BUDGET_MIN:-100}" "${1:?DATA}" "${2:?RUNS}"
