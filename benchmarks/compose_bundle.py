"""A model folder with the depth files of one export and the pose file of another.

    python benchmarks/compose_bundle.py DEPTH_BUNDLE POSE_BUNDLE OUT

At inference the two networks are independent (the pose net reads only the images), so OUT gives
exactly DEPTH_BUNDLE's depth and POSE_BUNDLE's poses. disp.onnx (and disp_int8.onnx) are copied
from DEPTH_BUNDLE byte for byte, pose.onnx from POSE_BUNDLE; model.json is DEPTH_BUNDLE's with the
pose file's entry and equivalence checks taken from POSE_BUNDLE's, and ``pose_source`` naming the
checkpoint, step and configuration the pose net was exported from. Both exports must share the
network size, snippet, camera and baseline (their ONNX metadata is compared).
"""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import onnx

from undemon.atomic import atomic_write_text

_SHARED = ("input_height", "input_width", "snippet", "target_index", "baseline_m", "fx_px", "fy_px", "cx_px", "cy_px",
           "rotation_convention", "input_convention")


def _meta(path: Path) -> dict[str, str]:
    return {p.key: p.value for p in onnx.load(str(path), load_external_data=False).metadata_props}


def main(depth_dir: Path, pose_dir: Path, out: Path) -> None:
    d_sum = json.loads((depth_dir / "model.json").read_text())
    p_sum = json.loads((pose_dir / "model.json").read_text())
    d_meta, p_meta = _meta(depth_dir / "disp.onnx"), _meta(pose_dir / "pose.onnx")
    differ = [k for k in _SHARED if d_meta.get(k) != p_meta.get(k)]
    if differ:
        sys.exit(f"error: the exports differ in {', '.join(differ)}")
    out.mkdir(parents=True, exist_ok=False)
    for entry in list(d_sum["files"].values()) + list((d_sum.get("int8") or {}).values()):
        if entry["file"] != "pose.onnx":
            shutil.copyfile(depth_dir / entry["file"], out / entry["file"])
    shutil.copyfile(pose_dir / "pose.onnx", out / "pose.onnx")
    summary = dict(d_sum)
    summary["files"] = {**d_sum["files"], "pose": p_sum["files"]["pose"]}
    checks = [c for c in d_sum["equivalence"]["checks"] if c["model"] != "pose.onnx"]
    checks += [c for c in p_sum["equivalence"]["checks"] if c["model"] == "pose.onnx"]
    summary["equivalence"] = {**d_sum["equivalence"], "checks": checks}
    summary["pose_source"] = {k: p_sum[k] for k in ("checkpoint", "checkpoint_sha256", "step", "config")}
    summary["notes"] = list(d_sum.get("notes") or []) + [
        "pose.onnx is from another export than disp.onnx (pose_source): the networks are independent at inference"]
    atomic_write_text(out / "model.json", json.dumps(summary, indent=2) + "\n")
    print(f"wrote {out}: depth of {depth_dir}, poses of {pose_dir}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]))
