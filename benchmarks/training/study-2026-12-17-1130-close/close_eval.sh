#!/usr/bin/env bash
# a model folder on the close held-out streets (/work/data4/heldout-close): depth on every frame, pose of each drive,
# as models/eval_default.sh scores the other held-out sets (BASELINES=0), into OUT/depth_heldout-close.* and
# OUT/pose_heldout-close_NN.*
#   close_eval.sh MODEL_DIR OUT
set -euo pipefail
SETS=heldout-close BASELINES=0 /work/main/models/eval_default.sh "${1:?MODEL_DIR}" /work/data4 "${2:?OUT}"
