"""A model folder with the depth files of one export and the pose file of another.

    python benchmarks/compose_bundle.py DEPTH_BUNDLE POSE_BUNDLE OUT

At inference the two networks are independent (the pose net reads only the images), so OUT gives
exactly DEPTH_BUNDLE's depth and POSE_BUNDLE's poses. disp.onnx (and disp_int8.onnx) are copied
from DEPTH_BUNDLE byte for byte, pose.onnx from POSE_BUNDLE; model.json is DEPTH_BUNDLE's with the
pose file's entry and equivalence checks taken from POSE_BUNDLE's, and ``pose_source`` naming the
checkpoint, step and configuration the pose net was exported from. Both exports must share the
snippet, camera and baseline (their ONNX metadata is compared, the baseline as a number); the two networks may run at
different input sizes (a depth network exported at 256x512 beside a 128x256 pose network), and
then the cameras are compared at the depth network's size.
"""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import onnx

from undemon.atomic import atomic_write_text
from undemon.camera import Camera

_SHARED = ("snippet", "target_index", "rotation_convention", "input_convention")
_CAMERA = ("fx_px", "fy_px", "cx_px", "cy_px")


def _meta(path: Path) -> dict[str, str]:
    return {p.key: p.value for p in onnx.load(str(path), load_external_data=False).metadata_props}


def _camera(meta: dict[str, str]) -> Camera:
    """The camera an ONNX file's metadata records, at its input size (pixels)."""
    return Camera(*(float(meta[k]) for k in _CAMERA), int(meta["input_width"]), int(meta["input_height"]))


def main(depth_dir: Path, pose_dir: Path, out: Path) -> None:
    d_sum = json.loads((depth_dir / "model.json").read_text())
    p_sum = json.loads((pose_dir / "model.json").read_text())
    d_meta, p_meta = _meta(depth_dir / "disp.onnx"), _meta(pose_dir / "pose.onnx")
    differ = [k for k in _SHARED if d_meta.get(k) != p_meta.get(k)]
    if abs(float(d_meta["baseline_m"]) - float(p_meta["baseline_m"])) > 1e-9 * float(d_meta["baseline_m"]):
        differ.append("baseline_m")  # as numbers: 0.54 and 0.540000000000121 are one rig
    d_cam, p_cam = _camera(d_meta), _camera(p_meta).scaled(_camera(d_meta).width, _camera(d_meta).height)
    differ += [k for k, a, b in zip(_CAMERA, (d_cam.fx, d_cam.fy, d_cam.cx, d_cam.cy),
                                    (p_cam.fx, p_cam.fy, p_cam.cx, p_cam.cy)) if abs(a - b) > 1e-6 * max(1.0, abs(a))]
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
