#!/usr/bin/env bash
# The replicate arm: the lanes arm's recipe (../l256_arm.sh) from the bundled model on DATA with replicate.toml
# (seed 9), as "replicate", one thread at nice 2, for BUDGET_MIN minutes (default 200); resumes its last.pt.
#   Usage: launch_replicate.sh DATA RUNS
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" replicate "${BUDGET_MIN:-200}" "${1:?DATA}" "${2:?RUNS}" --config "$st/replicate.toml"
