#!/usr/bin/env bash
# The mixed leafy run again on DATA: the tall study's 40 drives and the 28 residential drives under train-narrow
# together; the same init, seed and options; one thread at nice 2, for BUDGET_MIN minutes (default 40).
#   Usage: launch.sh DATA RUNS   (the arm's command: ../l256_arm.sh)
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" narrow "${BUDGET_MIN:-40}" "${1:?DATA}" "${2:?RUNS}"
