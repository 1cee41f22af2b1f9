#!/usr/bin/env bash
# The leafy study's run again on DATA: 100 train-leafy drives rendered at 128x256 instead of its 40 at
# 256x512; the same init, seed and options; one thread at nice 2, for BUDGET_MIN minutes (default 40).
#   Usage: launch.sh DATA RUNS   (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" leafy100 "${BUDGET_MIN:-40}" "${1:?DATA}" "${2:?RUNS}"
