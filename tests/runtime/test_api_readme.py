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
    with pytest.raises(BadInputError, match="at least 2 frames"):
        model.odometry(frames[:1])
    with pytest.raises(BadInputError):
        model.depth(tmp_path / "missing.png")
