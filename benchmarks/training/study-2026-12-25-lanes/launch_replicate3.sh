#!/usr/bin/env bash
# The third replicate arm: the lanes arm's recipe (../l256_arm.sh) from the bundled model on DATA with replicate3.toml
# (seed 11), as "replicate3", one thread at nice 2, for BUDGET_MIN minutes (default 200); resumes its last.pt.
#   Usage: launch_replicate3.sh DATA RUNS
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" replicate3 "${BUDGET_MIN:-200}" "${1:?DATA}" "${2:?RUNS}" --config "$st/replicate3.toml"
