"""Write a checkpoint with the DispNet of one checkpoint and the PoseNet of another.

    python compose.py OUT.pt DISP_FROM.pt POSE_FROM.pt

The two networks are independent at inference (the pose net reads only the images), so the
result computes exactly the depth of DISP_FROM and the poses of POSE_FROM. Step, configuration,
camera and baseline are DISP_FROM's; both must share the camera, baseline and network shapes.
"""
import sys

from undemon.train.checkpoint import file_sha256, load_checkpoint, save_checkpoint
from undemon.train.init_weights import ARCHITECTURE_KEYS

out, disp_from, pose_from = sys.argv[1:4]
d, p = load_checkpoint(disp_from), load_checkpoint(pose_from)
assert d["camera"] == p["camera"] and d["baseline_m"] == p["baseline_m"]
assert all(d["config"].get(k) == p["config"].get(k) for k in ARCHITECTURE_KEYS)
state = {"step": int(d["step"]), "config": d["config"], "disp_net": d["disp_net"], "pose_net": p["pose_net"],
         "camera": d["camera"], "baseline_m": d["baseline_m"],
         "composed_from": {"disp_net": {"file": disp_from, "sha256": file_sha256(disp_from)},
                           "pose_net": {"file": pose_from, "sha256": file_sha256(pose_from)}}}
save_checkpoint(out, state)
print(f"wrote {out}: DispNet of {disp_from}, PoseNet of {pose_from}")
