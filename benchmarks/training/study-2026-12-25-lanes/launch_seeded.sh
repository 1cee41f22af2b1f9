#!/usr/bin/env bash
# A replicate arm NAME: the lanes arm's recipe (../l256_arm.sh) from the bundled model on DATA with NAME.toml
# beside this script (its seed), one thread at nice 2, for BUDGET_MIN minutes (default 200); resumes its last.pt.
#   Usage: launch_seeded.sh NAME DATA RUNS
st=$(cd "$(dirname "$0")" && pwd); name=${1:?NAME}
exec "$st/../l256_arm.sh" "$st" "$name" "${BUDGET_MIN:-200}" "${2:?DATA}" "${3:?RUNS}" --config "$st/$name.toml"
