"""Depth metrics against hand-computed values."""

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.depth_metrics import (
    compute_depth_metrics,
    d1_all,
    eigen_crop_mask,
    evaluate_depth_maps,
    garg_crop_mask,
)


def _gt(h=40, w=64, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(2.0, 60.0, size=(h, w)).astype(np.float32)


def test_ground_truth_against_itself_is_perfect():
    gt = _gt()
    m = compute_depth_metrics(gt.ravel(), gt.ravel())
    for k in ("abs_rel", "sq_rel", "rmse", "rmse_log"):
        assert m[k] == pytest.approx(0.0, abs=1e-12)
    assert m["d1"] == m["d2"] == m["d3"] == 1.0


def test_known_scale_factor():
    g = _gt().ravel().astype(np.float64)
    k = 1.1
    m = compute_depth_metrics(g, k * g)
    assert m["abs_rel"] == pytest.approx(0.1)
    assert m["sq_rel"] == pytest.approx(0.01 * g.mean())
    assert m["rmse"] == pytest.approx(0.1 * np.sqrt(np.mean(g ** 2)))
    assert m["rmse_log"] == pytest.approx(np.log(1.1))
    assert m["d1"] == 1.0
    m = compute_depth_metrics(g, 1.3 * g)  # 1.25 < 1.3 < 1.5625
    assert (m["d1"], m["d2"], m["d3"]) == (0.0, 1.0, 1.0)


def test_known_constant_offset():
    g = _gt().ravel().astype(np.float64)
    m = compute_depth_metrics(g, g + 0.5)
    assert m["rmse"] == pytest.approx(0.5)
    assert m["abs_rel"] == pytest.approx(0.5 * np.mean(1.0 / g))
    assert m["sq_rel"] == pytest.approx(0.25 * np.mean(1.0 / g))


def test_crop_masks_follow_the_truncated_fractions():
    h, w = 375, 1242
    g = garg_crop_mask(h, w)
    rows = np.nonzero(g.any(axis=1))[0]
    cols = np.nonzero(g.any(axis=0))[0]
    # 0.40810811*375 = 153.04, 0.99189189*375 = 371.96, 0.03594771*1242 = 44.65, 0.96405229*1242 = 1197.35
    assert (rows[0], rows[-1] + 1, cols[0], cols[-1] + 1) == (153, 371, 44, 1197)
    assert g.sum() == (371 - 153) * (1197 - 44)
    e = eigen_crop_mask(h, w)
    rows = np.nonzero(e.any(axis=1))[0]
    # 0.3324324*375 = 124.66, 0.91351351*375 = 342.57
    assert (rows[0], rows[-1] + 1) == (124, 342)


def test_evaluate_maps_median_scaling_and_resize():
    gt = _gt(80, 128)
    pred = 0.5 * gt
    mean, per = evaluate_depth_maps([gt], [pred], crop=None)
    assert mean["abs_rel"] == pytest.approx(0.5, rel=1e-5)
    mean, per = evaluate_depth_maps([gt], [pred], crop=None, median_scaling=True)
    assert mean["abs_rel"] == pytest.approx(0.0, abs=1e-6)
    assert per[0]["scale"] == pytest.approx(2.0, rel=1e-5)
    # a constant prediction at another resolution is resized to the ground truth's
    flat = np.full((80, 128), 20.0, np.float32)
    mean_small, _ = evaluate_depth_maps([flat], [np.full((20, 32), 10.0, np.float32)], crop="garg")
    assert mean_small["abs_rel"] == pytest.approx(0.5)


def test_clipping_and_depth_cap():
    gt = np.full((40, 60), 50.0, np.float32)
    gt[0, 0] = 90.0  # beyond the 80 m cap: ignored
    pred = np.full((40, 60), 200.0, np.float32)  # clipped to 80 m
    mean, per = evaluate_depth_maps([gt], [pred], crop=None)
    assert mean["abs_rel"] == pytest.approx(30.0 / 50.0)
    assert per[0]["valid_px"] == 40 * 60 - 1


def test_images_without_valid_pixels_are_left_out():
    far = np.full((10, 10), 50.0, np.float32)  # gt == 50 is not < 50: nothing valid at the 50 m cap
    near = np.full((10, 10), 10.0, np.float32)
    mean, per = evaluate_depth_maps([far, near], [far, near * 1.1], crop=None, max_depth=50.0)
    assert per[0]["valid_px"] == 0 and np.isnan(per[0]["abs_rel"])
    assert mean["abs_rel"] == pytest.approx(0.1) and mean["num_images"] == 1
    with pytest.raises(BadInputError, match="none of the 1 images"):
        evaluate_depth_maps([far], [far], crop=None, max_depth=50.0)


def test_mean_is_over_images():
    g1 = np.full((10, 10), 10.0, np.float32)
    g2 = np.full((20, 20), 10.0, np.float32)
    mean, per = evaluate_depth_maps([g1, g2], [g1 * 1.2, g2], crop=None)
    assert [p["abs_rel"] for p in per] == pytest.approx([0.2, 0.0])
    assert mean["abs_rel"] == pytest.approx(0.1)


def test_d1_all_thresholds():
    gt = np.array([[100.0, 100.0, 20.0, 20.0, 0.0]])
    pred = np.array([[104.0, 106.0, 23.0, 22.9, 50.0]])
    # 4 px / 4 % -> good; 6 px / 6 % -> bad; 3 px / 15 % -> bad; 2.9 px -> good; gt 0 -> ignored
    assert d1_all(gt, pred) == pytest.approx(50.0)


def test_bad_input_is_reported():
    gt = _gt()
    with pytest.raises(BadInputError, match="2 ground-truth maps but 1"):
        evaluate_depth_maps([gt, gt], [gt])
    with pytest.raises(BadInputError):
        compute_depth_metrics(np.ones(3), np.ones(4))


def test_invalid_predicted_pixels_count_as_max_depth_and_are_never_dropped():
    """NaN is the package's one invalid-pixel convention (undemon.disparity): such a pixel is
    evaluated as max_depth, like a zero disparity (+inf before), and counted."""
    from undemon.eval.depth_metrics import evaluate_depth_map

    gt = np.full((4, 4), 10.0, np.float32)
    pred = gt.copy()
    pred[0, 0] = np.nan
    m = evaluate_depth_map(gt, pred, crop=None, max_depth=80.0)
    assert m["valid_px"] == 16 and m["invalid_pred_px"] == 1
    assert m["abs_rel"] == pytest.approx((80.0 - 10.0) / 10.0 / 16)
    inf = gt.copy()
    inf[0, 0] = np.inf
    assert evaluate_depth_map(gt, inf, crop=None)["abs_rel"] == pytest.approx(m["abs_rel"])
    scaled = evaluate_depth_map(gt, pred * 2, crop=None, median_scaling=True)  # median over valid pixels
    assert scaled["scale"] == pytest.approx(0.5) and scaled["abs_rel"] == pytest.approx(m["abs_rel"])


def test_uncapped_ground_truth_for_the_kitti_split():
    from undemon.eval.depth_metrics import evaluate_depth_map

    gt = np.full((4, 4), 100.0, np.float32)  # beyond 80 m
    pred = np.full((4, 4), 50.0, np.float32)
    assert evaluate_depth_map(gt, pred, crop=None)["valid_px"] == 0
    m = evaluate_depth_map(gt, pred, crop=None, cap_gt=False)
    assert m["valid_px"] == 16 and m["abs_rel"] == pytest.approx(0.5)
    m = evaluate_depth_map(gt, np.full((4, 4), 120.0, np.float32), crop=None, cap_gt=False)
    assert m["abs_rel"] == pytest.approx(0.2)  # the prediction is still clipped to 80 m


def test_d1_all_counts_pixels_without_a_predicted_disparity_as_bad():
    """A NaN difference fails both threshold tests: it must still count as bad (an all-NaN
    prediction is 100 % bad, not 0 %)."""
    gt = np.full((2, 3), 50.0)
    assert d1_all(gt, np.full((2, 3), np.nan)) == pytest.approx(100.0)
    pred = np.array([[50.0, np.nan, np.inf], [0.0, -2.0, 51.0]])
    # exact, NaN, inf, zero, negative, 1 px off -> 4 of 6 bad
    assert d1_all(gt, pred) == pytest.approx(100.0 * 4 / 6)


def test_d1_all_is_the_same_from_saved_depths_and_from_a_model(tmp_path):
    """undemon-eval depth --pred (a STEM_depth.npy, NaN where there is no depth) and --model (the
    network's disparity, <= 0 there) judge the same pixels bad."""
    from undemon.eval.depth_data import DepthSample
    from undemon.eval.predictions import folder_predictor, model_predictor

    h, w, fx, b = 4, 8, 100.0, 0.5
    gt_disp = np.full((h, w), 20.0, np.float32)
    disp_fraction = np.full((h, w), 20.0 / w, np.float32)
    disp_fraction[0, :3] = 0.0  # the network gave no depth here
    disp_fraction[1, 0] = -0.01
    depth = np.where(disp_fraction > 0, fx * b / np.maximum(disp_fraction * w, 1e-9), np.nan).astype(np.float32)
    np.save(tmp_path / "f_depth.npy", depth)
    sample = DepthSample("f", gt_depth=fx * b / gt_disp, fx=fx, baseline=b, image=tmp_path / "f.png",
                         gt_disp_px=gt_disp)
    from_model = model_predictor(lambda _path: disp_fraction, 0.54)(0, sample)[1]  # its own baseline
    from_files = folder_predictor(tmp_path, ["f"])(0, sample)[1]
    expected = 100.0 * 4 / (h * w)
    assert d1_all(gt_disp, from_model) == pytest.approx(expected)
    assert d1_all(gt_disp, from_files) == pytest.approx(expected)
    assert sample.baseline == b  # the predictor does not change the shared sample
