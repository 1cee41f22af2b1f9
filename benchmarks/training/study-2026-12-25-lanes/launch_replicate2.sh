#!/usr/bin/env bash
# The second replicate arm: the lanes arm's recipe (../l256_arm.sh) from the bundled model on DATA with replicate2.toml
# (seed 10), as "replicate2", one thread at nice 2, for BUDGET_MIN minutes (default 200); resumes its last.pt.
#   Usage: launch_replicate2.sh DATA RUNS
st=$(cd "$(dirname "$0")" && pwd)
exec "$st/../l256_arm.sh" "$st" replicate2 "${BUDGET_MIN:-200}" "${1:?DATA}" "${2:?RUNS}" --config "$st/replicate2.toml"
