"""Velodyne ground truth of the synthetic generator against its rendered depth."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from undemon.cli.evaluate import main
from undemon.data.synth import generate
from undemon.eval.velodyne_gt import velodyne_to_depth_map
from undemon.formats import read_cam_to_cam, read_depth_png, read_split, read_velo_to_cam, read_velodyne

H, W = 64, 128


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth")
    generate(out, layout="raw", sequences=1, frames=2, height=H, width=W, seed=3)
    return out


def _frame(root, entry):
    date = entry.folder.split("/")[0]
    c2c = read_cam_to_cam(root / date / "calib_cam_to_cam.txt")
    v2c = read_velo_to_cam(root / date / "calib_velo_to_cam.txt")
    pts = read_velodyne(root / entry.folder / "velodyne_points" / "data" / f"{entry.frame:010d}.bin")
    dense = read_depth_png(root / entry.folder / "proj_depth" / "groundtruth" / "image_02" / f"{entry.frame:010d}.png")
    return c2c, v2c, pts, dense


def test_projection_matches_the_rendered_depth(synth):
    for entry in read_split(synth / "splits" / "test_files.txt"):
        c2c, v2c, pts, dense = _frame(synth, entry)
        w, h = (int(v) for v in c2c["S_rect_02"])
        assert (w, h) == (W, H)
        # the generator back-projects 0-based pixel centres: offset 0 lands every point on its pixel
        d0 = velodyne_to_depth_map(pts, c2c["P_rect_02"], c2c["R_rect_00"], v2c, H, W, pixel_offset=0)
        m0 = d0 > 0
        assert m0.sum() > 0.8 * len(pts)  # a few points may share a pixel
        assert np.abs(d0[m0] - dense[m0]).max() < 2.5e-3  # PNG quantisation: 1/512 m
        # the KITTI devkit offset moves the same map one pixel up and to the left
        d1 = velodyne_to_depth_map(pts, c2c["P_rect_02"], c2c["R_rect_00"], v2c, H, W, pixel_offset=1)
        assert np.array_equal(d1[:-1, :-1], d0[1:, 1:])
        assert not d1[-1].any() and not d1[:, -1].any()


def test_cli_velodyne_ground_truth_of_the_rendered_depth(synth, tmp_path):
    entries = read_split(synth / "splits" / "test_files.txt")
    dense = np.stack([_frame(synth, e)[3] for e in entries])
    np.savez(tmp_path / "pred.npz", depth=dense)
    runner = CliRunner()
    res = runner.invoke(main, ["depth", "--data", str(synth), "--split", str(synth / "splits" / "test_files.txt"),
                               "--pred", str(tmp_path / "pred.npz"), "--velodyne-offset", "0", "--crop", "none",
                               "--json", str(tmp_path / "v0.json")])
    assert res.exit_code == 0, res.output
    v0 = json.loads((tmp_path / "v0.json").read_text())
    assert v0["abs_rel"] < 1e-3 and v0["d1"] == 1.0
    res = runner.invoke(main, ["depth", "--data", str(synth), "--split", str(synth / "splits" / "test_files.txt"),
                               "--pred", str(tmp_path / "pred.npz"), "--crop", "none",
                               "--json", str(tmp_path / "v1.json")])
    assert res.exit_code == 0, res.output
    v1 = json.loads((tmp_path / "v1.json").read_text())
    assert v1["abs_rel"] > v0["abs_rel"]  # one-pixel shift: errors at depth edges
    res = runner.invoke(main, ["depth", "--data", str(synth), "--split", str(synth / "splits" / "test_files.txt"),
                               "--pred", str(tmp_path / "pred.npz"), "--gt-source", "png",
                               "--json", str(tmp_path / "p.json")])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "p.json").read_text())["abs_rel"] == pytest.approx(0.0, abs=1e-6)
