"""Images smaller than the network's coarsest feature map (input / 128) are refused where every
image reaches the networks (``undemon.runtime.image.to_network_input``): depth and pose, files
and arrays, the CLI naming the file; the smallest accepted size still works."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error, run
from undemon.cli.infer import main as infer_main
from undemon.errors import BadInputError
from undemon.model_format import NETWORK_STRIDE
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import smallest_image, to_network_input
from undemon.runtime.motion import PoseNetSource


def test_the_minimum_is_the_coarsest_feature_map() -> None:
    assert NETWORK_STRIDE == 2 ** 7  # DispNet and PoseNet: 7 stride-2 stages
    assert smallest_image(128, 256) == (2, 1) and smallest_image(256, 512) == (4, 2)
    with pytest.raises(BadInputError, match=r"frame.png: image is 3x1 pixels, .*\(4x2 cells at its 512x256 input"):
        to_network_input(np.zeros((1, 3, 3), np.uint8), 256, 512, name="frame.png")
    assert to_network_input(np.zeros((2, 4, 3), np.uint8), 256, 512).shape == (1, 3, 256, 512)
    hwc = to_network_input(np.zeros((2, 4, 3), np.uint8), 256, 512, channels_last=True)
    np.testing.assert_array_equal(hwc, to_network_input(np.zeros((2, 4, 3), np.uint8), 256, 512).transpose(0, 2, 3, 1))


def test_a_1x1_image_is_refused_by_the_cli_naming_it(tiny_model_dir: Path, tmp_path: Path) -> None:
    one = tmp_path / "one.png"
    cv2.imwrite(str(one), np.full((1, 1, 3), 90, np.uint8))
    out = tmp_path / "out"
    res = run(infer_main, "depth", one, "--out", out, "--model", tiny_model_dir)
    one_line_error(res, 2, f"{one}: image is 1x1 pixels", "coarsest feature map", "at least 2x1 pixels")
    assert not (out / "one_depth.npy").exists()
    two = tmp_path / "two.png"  # the smallest the 128x256 network takes
    cv2.imwrite(str(two), np.full((1, 2, 3), 90, np.uint8))
    res = run(infer_main, "depth", two, "--out", out, "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    assert np.load(out / "two_depth.npy").shape == (1, 2)


def test_arrays_are_refused_for_depth_and_pose(tiny_model_dir: Path) -> None:
    models = ModelBundle.load(tiny_model_dir, precision="fp32", backend="onnxruntime")
    with pytest.raises(BadInputError, match="image is 1x1 pixels"):
        DepthEstimator(models)(np.zeros((1, 1, 3), np.uint8))
    pose = PoseNetSource(models)
    for channels_last in (False, True):  # the OpenVINO session takes channels-last input
        pose.model.session.channels_last = channels_last
        with pytest.raises(BadInputError, match="image is 1x1 pixels"):
            pose.prepare(np.zeros((1, 1, 3), np.uint8))
        assert pose.prepare(np.zeros((1, 2, 3), np.uint8)).shape == ((128, 256, 3) if channels_last else (3, 128, 256))
