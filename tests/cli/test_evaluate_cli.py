"""`undemon-eval pose` and `undemon-eval depth` end to end on small hand-made KITTI files."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from cli_checks import one_line_error
from undemon.cli.evaluate import main
from undemon.formats import write_cam_to_cam, write_velo_to_cam

POSE_KEYS = ("ate_snippet_m", "ate_se3_rmse_m", "ate_sim3_rmse_m", "rpe_trans_rmse_m", "t_err_pct",
             "r_err_deg_per_100m")
DEPTH_KEYS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1", "d2", "d3")


def _write_poses(path: Path, poses: np.ndarray) -> Path:
    np.savetxt(path, poses[:, :3, :].reshape(len(poses), 12), fmt="%.9e")
    return path


def _line(n: int, step: float) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = step * np.arange(n)
    return T


def _run(args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_pose_json_has_the_required_keys(tmp_path):
    gt = _write_poses(tmp_path / "09.txt", _line(200, 1.0))
    pred = _write_poses(tmp_path / "pred.txt", _line(200, 0.9))
    res = _run(["pose", "--gt", gt, "--pred", pred, "--json", tmp_path / "out.json", "--plot", tmp_path / "t.png"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "out.json").read_text())
    for k in POSE_KEYS:
        assert isinstance(data[k], float), k
    assert data["rpe_trans_rmse_m"] == pytest.approx(0.1, rel=1e-6)
    assert data["ate_sim3_rmse_m"] == pytest.approx(0.0, abs=1e-6)
    # 3-frame snippets: positions 0, 1, 2 vs 0, .9, 1.8 -> sqrt(.01 + .04) / 3
    assert data["ate_snippet_m"] == pytest.approx(np.sqrt(0.05) / 3, rel=1e-6)
    assert data["t_err_pct"] > 9.9 and data["r_err_deg_per_100m"] == pytest.approx(0.0, abs=1e-6)
    assert data["sequences"]["09"]["num_frames"] == 200
    assert "ATE snip m" in res.output and "09" in res.output
    assert cv2.imread(str(tmp_path / "t.png")) is not None


def test_pose_several_sequences_and_short_trajectory_note(tmp_path):
    gt_a = _write_poses(tmp_path / "a.txt", _line(60, 1.0))  # 59 m: no devkit segment
    gt_b = _write_poses(tmp_path / "b.txt", _line(150, 1.0))
    pred_b = _write_poses(tmp_path / "pb.txt", _line(150, 1.1))
    res = _run(["pose", "--gt", gt_a, "--pred", gt_a, "--gt", gt_b, "--pred", pred_b,
                "--seq", "00", "--seq", "05", "--snippet", "5", "--json", tmp_path / "o.json",
                "--plot", tmp_path / "two.png"])
    assert res.exit_code == 0, res.output
    plot = cv2.imread(str(tmp_path / "two.png"))
    assert plot.shape[1] == 2 * plot.shape[0]  # one square panel per sequence
    data = json.loads((tmp_path / "o.json").read_text())
    assert data["sequences"]["00"]["t_err_pct"] is None  # NaN -> null
    assert data["sequences"]["00"]["notes"]
    assert data["t_err_pct"] == pytest.approx(data["sequences"]["05"]["t_err_pct"])  # NaN-aware mean
    assert data["rpe_trans_rmse_m"] == pytest.approx(0.05, rel=1e-6)  # mean of 0 and 0.1
    assert data["snippet"] == 5
    assert "mean" in res.output and "note:" in res.output


def test_pose_errors_are_one_line_exit_2(tmp_path):
    gt = _write_poses(tmp_path / "gt.txt", _line(50, 1.0))
    short = _write_poses(tmp_path / "short.txt", _line(40, 1.0))
    res = _run(["pose", "--gt", gt, "--pred", short])
    assert res.exit_code == 2
    assert "short.txt: 40 poses, but" in res.output and "Traceback" not in res.output
    res = _run(["pose", "--gt", gt, "--pred", tmp_path / "missing.txt"])
    assert res.exit_code == 2 and "missing.txt" in res.output
    res = _run(["pose", "--gt", gt])
    assert res.exit_code == 2 and "--pred" in res.output
    res = _run(["pose", "--gt", gt, "--pred", gt, "--both-directions"])
    one_line_error(res, 2, "do not apply to --pred")
    res = _run(["pose", "--gt", gt, "--pred", gt, "--plot", tmp_path / "plot.nosuchformat"])
    assert res.exit_code == 3 and "cannot write the plot" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gt.txt", "short.txt"]  # no partial files


# ------------------------------------------------------------------------------------------ depth

H, W, FX, B = 24, 80, 60.0, 0.5
DATE = "2011_01_01"
DRIVE = f"{DATE}/{DATE}_drive_0001_sync"
DEPTHS = (10.0, 20.0, 30.0)
V2C = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, -0.1], [1.0, 0.0, 0.0, 0.2], [0, 0, 0, 1.0]])


def _make_raw(root: Path) -> Path:
    """A KITTI raw drive whose velodyne scans cover every pixel of a wall at DEPTHS[i] metres."""
    P2 = np.array([[FX, 0, W / 2, 0.0], [0, FX, H / 2, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -FX * B
    write_cam_to_cam(root / DATE / "calib_cam_to_cam.txt",
                     {"S_rect_02": np.array([W, H]), "R_rect_00": np.eye(3), "P_rect_02": P2,
                      "S_rect_03": np.array([W, H]), "P_rect_03": P3})
    write_velo_to_cam(root / DATE / "calib_velo_to_cam.txt", V2C)
    vel = root / DRIVE / "velodyne_points" / "data"
    vel.mkdir(parents=True)
    u, v = np.meshgrid(np.arange(W) + 1.0, np.arange(H) + 1.0)  # +1: the devkit's 1-based pixels
    lines = []
    for i, z in enumerate(DEPTHS):
        cam = np.stack([(u - W / 2) * z / FX, (v - H / 2) * z / FX, np.full_like(u, z), np.ones_like(u)], -1)
        velo = cam.reshape(-1, 4) @ np.linalg.inv(V2C).T
        velo[:, 3] = 0.3
        velo.astype(np.float32).tofile(vel / f"{i:010d}.bin")
        lines.append(f"{DRIVE} {i:010d} l")
    split = root / "test_files.txt"
    split.write_text("\n".join(lines) + "\n")
    return split


def _disparities(scale: float = 1.0, shape=(H, W)) -> np.ndarray:
    """[N, h, w] fraction-of-width disparities of depth scale * DEPTHS[i]."""
    return np.stack([np.full(shape, FX * B / (scale * z * W), np.float32) for z in DEPTHS])


def test_depth_raw_split_from_velodyne(tmp_path):
    split = _make_raw(tmp_path)
    np.save(tmp_path / "exact.npy", _disparities(1.0, shape=(12, 40)))  # other resolution: resized
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "exact.npy",
                "--json", tmp_path / "d.json"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "d.json").read_text())
    for k in DEPTH_KEYS:
        assert isinstance(data[k], float), k
    assert data["abs_rel"] == pytest.approx(0.0, abs=1e-5) and data["d1"] == 1.0
    assert data["num_images"] == 3 and len(data["per_image"]) == 3
    assert "Abs Rel" in res.output

    np.save(tmp_path / "far.npy", _disparities(1.2))
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "far.npy",
                "--crop", "eigen", "--json", tmp_path / "far.json"])
    assert res.exit_code == 0, res.output
    far = json.loads((tmp_path / "far.json").read_text())
    assert far["abs_rel"] == pytest.approx(0.2, rel=1e-4)
    assert far["rmse"] == pytest.approx(np.mean([0.2 * z for z in DEPTHS]), rel=1e-4)

    np.savez(tmp_path / "half.npz", disp=_disparities(0.5))
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "half.npz",
                "--median-scaling", "--max-depth", "25", "--json", tmp_path / "med.json"])
    assert res.exit_code == 0, res.output
    med = json.loads((tmp_path / "med.json").read_text())
    assert med["abs_rel"] == pytest.approx(0.0, abs=1e-5)
    assert med["num_images"] == 2  # the 30 m wall is beyond the 25 m cap
    assert med["per_image"][0]["scale"] == pytest.approx(2.0, rel=1e-4)


def test_depth_errors_are_one_line_exit_2(tmp_path):
    split = _make_raw(tmp_path)
    np.save(tmp_path / "two.npy", _disparities()[:2])
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "two.npy"])
    assert res.exit_code == 2
    assert "two.npy: 2 predictions, but the split has 3 images" in res.output and "Traceback" not in res.output
    (tmp_path / DRIVE / "velodyne_points" / "data" / "0000000001.bin").unlink()
    np.save(tmp_path / "three.npy", _disparities())
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "three.npy"])
    assert res.exit_code == 2 and "0000000001.bin" in res.output
    res = _run(["depth", "--data", tmp_path, "--split", tmp_path / "nope.txt", "--pred", tmp_path / "three.npy"])
    assert res.exit_code == 2 and "nope.txt" in res.output
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "three.npy", "--mirror-average"])
    one_line_error(res, 2, "does not apply to --pred")


def test_depth_kitti_split_adds_d1_all(tmp_path):
    h, w = 30, 100
    (tmp_path / "training" / "disp_noc_0").mkdir(parents=True)
    gt_disp = np.full((h, w), 20.0, np.float32)
    gt_disp[:5] = 0  # no ground truth in the top rows
    cv2.imwrite(str(tmp_path / "training" / "disp_noc_0" / "000000_10.png"), (gt_disp * 256).astype(np.uint16))
    P2 = np.array([[700.0, 0, 50, 0], [0, 700, 15, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -700 * 0.54
    write_cam_to_cam(tmp_path / "training" / "calib_cam_to_cam" / "000000.txt", {"P_rect_02": P2, "P_rect_03": P3})
    split = tmp_path / "stereo.txt"
    split.write_text("training/image_2/000000_10.png\n")
    pred_px = np.full((h, w), 20.0, np.float32)
    pred_px[:, w // 2:] = 24.0  # 4 px and 20 % off: bad in half of the pixels
    np.save(tmp_path / "p.npy", (pred_px / w)[None])
    res = _run(["depth", "--data", tmp_path, "--split", split, "--pred", tmp_path / "p.npy",
                "--json", tmp_path / "k.json"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "k.json").read_text())
    assert data["d1_all"] == pytest.approx(50.0)
    # gt depth 700*0.54/20 = 18.9 m; half the pixels predict 18.9*20/24: abs_rel = 0.5 * (1 - 20/24)
    assert data["abs_rel"] == pytest.approx(0.5 * (1 - 20 / 24), rel=1e-4)
    assert "D1-all" in res.output


# ------------------------------------------------------------------------------- with a model


@pytest.fixture(scope="module")
def synth_both(tmp_path_factory):
    from undemon.data.synth import generate

    out = tmp_path_factory.mktemp("synth_eval")
    generate(out, layout="both", sequences=1, frames=5, height=64, width=128, seed=1)
    return out


def test_depth_and_pose_run_a_model(synth_both, tiny_model_dir, tmp_path):
    split = synth_both / "splits" / "test_files.txt"
    res = _run(["depth", "--data", synth_both, "--split", split, "--model", tiny_model_dir, "--gt-source", "png",
                "--json", tmp_path / "d.json"])
    assert res.exit_code == 0, res.output
    d = json.loads((tmp_path / "d.json").read_text())
    assert d["num_images"] == 5 and all(isinstance(d[k], float) for k in DEPTH_KEYS)
    res = _run(["pose", "--gt", synth_both / "poses" / "00.txt", "--seq-dir", synth_both / "sequences" / "00",
                "--model", tiny_model_dir, "--json", tmp_path / "p.json", "--plot", tmp_path / "p.png"])
    assert res.exit_code == 0, res.output
    p = json.loads((tmp_path / "p.json").read_text())
    assert p["sequences"]["00"]["num_frames"] == 5
    assert all(isinstance(p[k], float) for k in POSE_KEYS if not k.endswith(("pct", "100m")))
    assert p["t_err_pct"] is None  # a 5-frame drive is far shorter than 100 m
    res = _run(["pose", "--gt", synth_both / "poses" / "00.txt", "--seq-dir", synth_both / "sequences" / "00",
                "--model", tmp_path / "no_model"])
    assert res.exit_code == 2 and "no_model" in res.output
    # the mirrored runs and the two-way steps change the figures and keep the outputs' form
    res = _run(["depth", "--data", synth_both, "--split", split, "--model", tiny_model_dir, "--gt-source", "png",
                "--mirror-average", "--json", tmp_path / "dm.json"])
    assert res.exit_code == 0, res.output
    dm = json.loads((tmp_path / "dm.json").read_text())
    assert dm["num_images"] == 5 and dm["abs_rel"] != d["abs_rel"]
    res = _run(["pose", "--gt", synth_both / "poses" / "00.txt", "--seq-dir", synth_both / "sequences" / "00",
                "--model", tiny_model_dir, "--mirror-average", "--both-directions", "--json", tmp_path / "pm.json"])
    assert res.exit_code == 0, res.output
    pm = json.loads((tmp_path / "pm.json").read_text())
    assert pm["sequences"]["00"]["num_frames"] == 5 and pm["ate_se3_rmse_m"] != p["ate_se3_rmse_m"]


def test_pose_plot_format_is_checked_before_any_work(tmp_path):
    """A --plot name OpenCV cannot write fails first (exit 3), not after the poses are read and scored."""
    gt = _write_poses(tmp_path / "gt.txt", _line(50, 1.0))
    res = _run(["pose", "--gt", gt, "--pred", tmp_path / "missing.txt", "--plot", tmp_path / "t.svg"])
    one_line_error(res, 3, "t.svg: cannot write the plot in this format", ".png")


def test_pose_with_the_principal_point_centred(synth_both, tiny_model_dir, tmp_path):
    """--centre-principal-point changes how --seq-dir is run (and refuses --pred files)."""
    args = ["pose", "--gt", synth_both / "poses" / "00.txt", "--seq-dir", synth_both / "sequences" / "00",
            "--model", tiny_model_dir]
    res = _run([*args, "--json", tmp_path / "p.json"])
    assert res.exit_code == 0, res.output
    res = _run([*args, "--centre-principal-point", "--json", tmp_path / "c.json"])
    assert res.exit_code == 0, res.output
    plain, centred = (json.loads((tmp_path / n).read_text()) for n in ("p.json", "c.json"))
    assert centred["sequences"]["00"]["num_frames"] == 5
    assert centred["ate_se3_rmse_m"] != plain["ate_se3_rmse_m"]
    res = _run(["pose", "--gt", synth_both / "poses" / "00.txt", "--pred", synth_both / "poses" / "00.txt",
                "--centre-principal-point"])
    one_line_error(res, 2, "do not apply to --pred")
