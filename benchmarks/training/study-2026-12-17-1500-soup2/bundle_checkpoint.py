"""The networks of an exported model folder written as an undemon-train checkpoint, so that
``python -m undemon.train.average`` can average them with checkpoints of runs that started from it.

    python bundle_checkpoint.py MODEL_DIR TEMPLATE.pt OUT.pt

The networks are read as ``undemon-train --init MODEL_DIR`` reads them; the configuration, camera and
baseline are TEMPLATE's (a checkpoint of a run started from MODEL_DIR with --init), the step 0.
"""

import sys

from undemon.train.checkpoint import load_checkpoint, save_checkpoint
from undemon.train.init_weights import load_init

model_dir, template, out = sys.argv[1:4]
init = load_init(model_dir)
t = load_checkpoint(template)
assert all(t["config"].get(k) == v for k, v in init.net_config.items()), "the template's networks differ"
save_checkpoint(out, {"step": 0, "config": t["config"], "disp_net": init.disp_state, "pose_net": init.pose_state,
                      "camera": t["camera"], "baseline_m": t["baseline_m"]})
print(f"wrote {out}: {model_dir}'s networks ({init.step} steps behind them) with {template}'s configuration")
