"""Saved predictions: file kinds, shapes, disparity -> depth conversion."""

from pathlib import Path

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.depth_data import DepthSample, disparity_to_depth, load_predictions


def test_npy_is_disparity_and_npz_names_the_kind(tmp_path):
    a = np.random.default_rng(0).uniform(0.01, 0.2, (3, 8, 16)).astype(np.float32)
    np.save(tmp_path / "d.npy", a)
    maps, kind = load_predictions(tmp_path / "d.npy")
    assert kind == "disp" and np.array_equal(maps, a)
    np.savez(tmp_path / "z.npz", depth=a * 100)
    maps, kind = load_predictions(tmp_path / "z.npz")
    assert kind == "depth" and np.allclose(maps, a * 100)
    np.savez(tmp_path / "c.npz", a[:, None].repeat(2, axis=1))  # [N, 2, H, W], one unnamed array
    maps, kind = load_predictions(tmp_path / "c.npz")
    assert kind == "disp" and maps.shape == (3, 8, 16)


def test_bad_prediction_files(tmp_path):
    with pytest.raises(BadInputError, match="not found"):
        load_predictions(tmp_path / "none.npy")
    (tmp_path / "junk.npy").write_bytes(b"not numpy")
    with pytest.raises(BadInputError, match="junk.npy: cannot read"):
        load_predictions(tmp_path / "junk.npy")
    np.save(tmp_path / "line.npy", np.zeros(5, np.float32))
    with pytest.raises(BadInputError, match=r"\[N, H, W\]"):
        load_predictions(tmp_path / "line.npy")
    np.save(tmp_path / "one_depth.npy", np.ones((4, 5), np.float32))  # one map, as undemon-infer writes it
    assert load_predictions(tmp_path / "one_depth.npy")[0].shape == (1, 4, 5)
    np.savez(tmp_path / "two.npz", a=np.zeros((1, 2, 2)), b=np.zeros((1, 2, 2)))
    with pytest.raises(BadInputError, match="disp or depth"):
        load_predictions(tmp_path / "two.npz")


def test_disparity_to_depth_uses_the_ground_truth_camera():
    s = DepthSample("x", np.zeros((20, 100), np.float32), fx=70.0, baseline=0.5, image=Path("x.png"))
    disp = np.full((10, 50), 0.05, np.float32)  # half resolution: resized
    depth, px = disparity_to_depth(disp, s)
    assert depth.shape == (20, 100) and np.allclose(px, 5.0)
    assert np.allclose(depth, 70.0 * 0.5 / (0.05 * 100))
    depth0, _ = disparity_to_depth(np.zeros((20, 100), np.float32), s)
    assert np.isnan(depth0).all()  # no disparity: NaN, the one invalid-pixel convention (undemon.disparity)
