"""The README's Python API snippet runs as written (from the repository root), and the API's
results match the lower-level runtime."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import undemon.runtime as ud
from undemon.errors import BadInputError

ROOT = Path(__file__).resolve().parents[2]


def _snippet() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_snippet_runs() -> None:
    proc = subprocess.run([sys.executable, "-c", _snippet()], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("backend: ")
    assert lines[1].startswith("(375, 1242) model training camera")
    assert lines[2] == "float32"
    assert re.fullmatch(r"\(20, 4, 4\) \d+\.\d\d m", lines[3])


def test_api_matches_the_runtime_and_refuses_bad_input(tmp_path: Path) -> None:
    model = ud.Model.load(backend="onnxruntime", precision="fp32", threads=1)
    bundle = ud.ModelBundle.load(None, need=("disp",), backend="onnxruntime", precision="fp32", threads=1)
    ref = ud.DepthEstimator(bundle)(ud.read_image(ROOT / "samples" / "street.png"))
    got = model.depth(ROOT / "samples" / "street.png")
    np.testing.assert_array_equal(got.depth_m, ref.depth_m)
    frames = sorted((ROOT / "samples" / "sequence" / "image_2").glob("*.png"))[:5]
    as_paths = model.odometry(frames)
    as_arrays = model.odometry([ud.read_image(f) for f in frames])
    np.testing.assert_array_equal(as_paths.poses, as_arrays.poses)
    assert as_paths.names == tuple(f.stem for f in frames) and as_arrays.names[0] == "0"
    np.testing.assert_array_equal(as_paths.poses[0], np.eye(4))
    assert as_paths.path_length_m > 0
    snippet = model.pose_source().snippet
    assert snippet == 3
    for count in (1, 2):  # the pose model's snippet length is the rule, before any frame is decoded
        with pytest.raises(BadInputError, match=f"^the frame list: {count} frames?: the pose model needs at least 3$"):
            model.odometry(frames[:count])
    short = tmp_path / "short"
    short.mkdir()
    for f in frames[:2]:
        (short / f.name).write_bytes(f.read_bytes())
    with pytest.raises(BadInputError, match=f"^{short}: 2 frames: the pose model needs at least 3$"):
        model.odometry(short)
    with pytest.raises(BadInputError):
        model.depth(tmp_path / "missing.png")


def test_api_depth_takes_the_calibration_file_that_undemon_infer_depth_takes(tmp_path: Path) -> None:
    """A frame of a KITTI sequence folder: Model.depth(path) finds SEQ/calib.txt as the command
    does (fx 700 px, not the fitted training camera) and gives the depth map the command writes."""
    from cli_checks import run
    from undemon.cli.infer import main as infer_main
    from undemon.formats import write_odometry_calib

    image = tmp_path / "seq" / "image_2" / "000000.png"
    image.parent.mkdir(parents=True)
    image.write_bytes((ROOT / "samples" / "street.png").read_bytes())
    P2 = np.array([[700.0, 0, 600.0, 0], [0, 700.0, 180.0, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -700.0 * 0.54
    write_odometry_calib(tmp_path / "seq" / "calib.txt", P2, P2, P2, P3, np.eye(4))
    model = ud.Model.load(backend="onnxruntime", precision="fp32", threads=1)
    got = model.depth(image)
    assert got.camera.fx == pytest.approx(700.0) and "calib.txt" in got.camera.source
    res = run(infer_main, "depth", image, "--out", tmp_path / "out", "--backend", "onnxruntime", "--precision",
              "fp32", "--threads", 1, "--save", "npy")
    assert res.exit_code == 0 and "camera: calibration file" in res.output, res.output
    np.testing.assert_array_equal(got.depth_m, np.load(tmp_path / "out" / "000000_depth.npy"))
    array = model.depth(ud.read_image(image))  # an array has no file beside it: the training camera
    assert array.camera.fx != pytest.approx(700.0)


def test_api_odometry_refuses_mixed_sizes_as_the_command_does() -> None:
    import cv2

    frames = [ud.read_image(f) for f in sorted((ROOT / "samples" / "sequence" / "image_2").glob("*.png"))[:4]]
    h, w = frames[0].shape[:2]
    frames[2] = cv2.resize(frames[2], (w // 2, h // 2))
    model = ud.Model.load(backend="onnxruntime", precision="fp32", threads=1)
    with pytest.raises(BadInputError,
                       match=rf"frame 2: frame is {w // 2}x{h // 2} but the sequence started at {w}x{h}"):
        model.odometry(frames)
