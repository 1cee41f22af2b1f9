#!/usr/bin/env bash
# One arm of the lanes study: the narrow run's recipe (../l256_arm.sh) from the bundled model on DATA,
# as NAME (lanes or control), one thread at nice 2, for BUDGET_MIN minutes (default 40).
#   Usage: launch.sh NAME DATA RUNS
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" "${1:?NAME}" "${BUDGET_MIN:-40}" "${2:?DATA}" "${3:?RUNS}"
