"""undemon.preprocess: the one resize the training loader and the runtime share."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.preprocess import resize, to_chw_unit


@pytest.mark.parametrize("size, interpolation", [
    ((300, 100), cv2.INTER_AREA),    # width shrinks, height grows: area
    ((200, 200), cv2.INTER_AREA),    # height shrinks only
    ((100, 300), cv2.INTER_AREA),    # width shrinks only
    ((600, 200), cv2.INTER_LINEAR),  # both grow
])
def test_area_when_either_side_shrinks(size: tuple[int, int], interpolation: int) -> None:
    image = np.random.default_rng(0).integers(0, 256, (150, 250, 3), dtype=np.uint8)
    np.testing.assert_array_equal(resize(image, *size), cv2.resize(image, size, interpolation=interpolation))


def test_training_loader_and_runtime_give_the_same_network_input(tmp_path: Path) -> None:
    from undemon.data.snippets import read_rgb
    from undemon.runtime.image import read_image, to_network_input

    rgb = np.random.default_rng(1).integers(0, 256, (375, 1242, 3), dtype=np.uint8)
    path = tmp_path / "frame.png"
    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    train = to_chw_unit(read_rgb(path), 128, 256)
    infer = to_network_input(read_image(path), 128, 256)[0]
    assert train.dtype == infer.dtype == np.float32
    np.testing.assert_array_equal(train, infer)
