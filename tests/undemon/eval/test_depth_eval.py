"""undemon/eval/depth_eval.py: a split scored by a library call, checked against predictions whose
errors are known exactly (the ground truth itself, twice it), on a rendered plain stereo folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from undemon.cli.synth import main as synth_main
from undemon.errors import BadInputError
from undemon.eval.depth_data import DepthSample
from undemon.eval.depth_eval import DepthProtocol, evaluate_depth, open_depth_split


@pytest.fixture(scope="module")
def plain(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plain") / "drive"
    args = ["--layout", "plain", "--sequences", "1", "--frames", "3", "--height", "64", "--width", "128",
            "--seed", "5", "--textures", "procedural"]
    res = CliRunner().invoke(synth_main, [str(out), *args])
    assert res.exit_code == 0, res.output
    return out


def _scaled_truth(factor: float):
    def predict(i: int, s: DepthSample) -> tuple[np.ndarray, np.ndarray]:
        depth = np.where(s.gt_depth > 0, factor * s.gt_depth, 10.0).astype(np.float32)
        return depth, s.fx * s.baseline / depth
    return predict


def test_the_truth_scores_zero_and_twice_it_scores_abs_rel_one(plain: Path) -> None:
    split = open_depth_split(plain, "plain")
    assert split.kind == "plain" and len(split.entries) == 3 and split.image_stems() == ["000000", "000001", "000002"]
    exact = evaluate_depth(split, _scaled_truth(1.0), DepthProtocol(crop="none"))
    assert exact.mean["abs_rel"] == pytest.approx(0.0, abs=1e-6) and exact.mean["d1"] == 1.0
    double = evaluate_depth(split, _scaled_truth(2.0), DepthProtocol(crop="none", max_depth=1000.0))
    assert double.mean["abs_rel"] == pytest.approx(1.0, rel=1e-5) and double.mean["d1"] == 0.0
    assert [m["name"] for m in double.per_image] == split.entries


def test_median_scaling_undoes_a_global_scale(plain: Path) -> None:
    split = open_depth_split(plain, "plain")
    result = evaluate_depth(split, _scaled_truth(2.0), DepthProtocol(crop="none", median_scaling=True,
                                                                     max_depth=1000.0))
    assert result.mean["abs_rel"] == pytest.approx(0.0, abs=1e-5)
    np.testing.assert_allclose(result.median_scales(), 0.5, rtol=1e-5)


def test_a_missing_folder_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="data folder not found"):
        open_depth_split(tmp_path / "none", "plain")
