"""estimate_depth: depth = f_x b / disparity_px at the input resolution, with the right camera."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort
import pytest

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.runtime import DepthEstimator, ModelBundle, estimate_depth
from undemon.runtime.depth import depth_from_disparity


def _scene(h: int, w: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([128 + 100 * np.sin(x / 23.0), 100 + 80 * np.cos(y / 17.0), (x * 255) // w], axis=2)
    return img.clip(0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def estimator(tiny_model_dir: Path) -> DepthEstimator:
    return DepthEstimator(ModelBundle.load(tiny_model_dir, need=("disp",), threads=1))


def test_formula_at_input_resolution(estimator: DepthEstimator, tiny_model_dir: Path) -> None:
    image = _scene(375, 1242)
    cam = Camera(721.5, 721.5, 609.6, 172.9, 1242, 375, source="test")
    res = estimator(image, cam)
    assert res.depth_m.shape == res.disparity_px.shape == (375, 1242) and res.depth_m.dtype == np.float32
    np.testing.assert_allclose(res.depth_m * res.disparity_px, 721.5 * 0.54, rtol=1e-5)
    # independent path: raw onnxruntime on the resized image, the disparity resized back, d * W_in
    sess = ort.InferenceSession(str(tiny_model_dir / "disp.onnx"), providers=["CPUExecutionProvider"])
    x = cv2.resize(image, (256, 128), interpolation=cv2.INTER_AREA).astype(np.float32).transpose(2, 0, 1)[None] / 255
    d_net = sess.run(["disp"], {"image": x})[0][0, 0]
    d_in = cv2.resize(d_net, (1242, 375), interpolation=cv2.INTER_LINEAR)
    np.testing.assert_allclose(res.disparity_px, d_in * 1242, rtol=1e-4)
    np.testing.assert_allclose(res.depth_m, 721.5 * 0.54 / (d_in * 1242), rtol=1e-4)
    assert res.n_invalid == 0 and res.camera is cam


def test_training_camera_makes_depth_resolution_independent(estimator: DepthEstimator) -> None:
    big = _scene(256, 512)
    small = cv2.resize(big, (256, 128), interpolation=cv2.INTER_AREA)
    d_big, d_small = estimator(big), estimator(small)
    assert d_big.camera.width == 512 and d_big.camera.fx == pytest.approx(2 * d_small.camera.fx)
    assert d_small.camera.fx == pytest.approx(180.0)  # the training camera at 256x128
    # the same scene at half the size: the same metric depth (fx and disparity_px both halve)
    down = cv2.resize(d_big.depth_m, (256, 128), interpolation=cv2.INTER_AREA)
    np.testing.assert_allclose(down, d_small.depth_m, rtol=2e-2)
    np.testing.assert_allclose(d_small.depth_m * d_small.disparity_px, 180.0 * 0.54, rtol=1e-5)


def test_camera_checks_and_invalid_pixels(estimator: DepthEstimator, tiny_model_dir: Path) -> None:
    image = _scene(100, 200)
    scaled = estimator(image, Camera(400.0, 400.0, 200.0, 100.0, 400, 200, source="2x"))  # same aspect
    assert scaled.camera.fx == pytest.approx(200.0) and scaled.camera.width == 200
    with pytest.raises(BadInputError, match="another aspect ratio"):
        estimator(image, Camera(400.0, 400.0, 200.0, 100.0, 400, 400))
    with pytest.raises(BadInputError, match="fx, fy > 0"):
        estimator(image, Camera(-1.0, 400.0, 100.0, 50.0, 200, 100))
    disp = np.array([[0.1, np.nan], [0.0, -0.2]], np.float32)
    res = depth_from_disparity(disp, Camera(100.0, 100.0, 1.0, 1.0, 2, 2), 0.5)
    assert res.n_invalid == 3 and res.depth_m[0, 0] == pytest.approx(100 * 0.5 / (0.1 * 2))
    assert np.isnan(res.depth_m[1]).all() and np.isnan(res.disparity_px[1]).all()
    convenience = estimate_depth(image, model=ModelBundle.load(tiny_model_dir, need=("disp",)))
    np.testing.assert_allclose(convenience.depth_m, estimator(image).depth_m, rtol=1e-6)
