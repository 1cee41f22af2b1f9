"""`undemon-eval` reads what `undemon-infer` writes and runs what `undemon-infer` runs:

* ``eval pose --seq-dir`` lists and orders frames like ``undemon-infer odometry`` (natural order,
  hidden files skipped) and chains them with the same job, so both give the same trajectory;
* ``eval depth --pred`` takes ``undemon-infer depth``'s ``--out`` folder (``STEM_depth.npy``,
  metres, NaN invalid) or those maps stacked, and scores them like the model run in-process.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from cli_checks import one_line_error, run
from undemon.cli.evaluate import main as eval_main
from undemon.cli.infer import main as infer_main
from undemon.errors import BadInputError
from undemon.eval.predictions import folder_predictor
from undemon.formats import read_kitti_poses

FRAMES = 12


@pytest.fixture(scope="module")
def frames_f1_to_f12(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """f1.png .. f12.png (a synthetic drive in time order) and a hidden .f0.png that is no frame."""
    from undemon.data.synth import generate

    root = tmp_path_factory.mktemp("synth_odo")
    generate(root, layout="odometry", sequences=1, frames=FRAMES, height=128, width=256, seed=5)
    src = sorted((root / "sequences" / "00" / "image_2").glob("*.png"))
    folder = root / "frames"
    folder.mkdir()
    for i, f in enumerate(src, start=1):
        shutil.copy(f, folder / f"f{i}.png")
    shutil.copy(src[-1], folder / ".f0.png")  # an editor's / a sync tool's hidden copy
    return folder


def _ate_se3(g: np.ndarray, p: np.ndarray) -> float:
    """Position RMSE (m) after the rigid motion that best maps p [N, 3] onto g [N, 3] (Horn / Kabsch)."""
    mg, mp = g.mean(0), p.mean(0)
    u, _, vt = np.linalg.svd((g - mg).T @ (p - mp))
    d = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    rot = u @ d @ vt
    return float(np.sqrt(np.mean(np.sum((g - (p - mp) @ rot.T - mg) ** 2, axis=1))))


def _window_ate(g: list[np.ndarray], p: list[np.ndarray]) -> float:
    """sqrt(sum_j ||g_j - p_j||^2) / n of one window's positions relative to its first frame."""
    return float(np.sqrt(sum(np.sum((a - b) ** 2) for a, b in zip(g, p))) / len(g))


def test_seq_dir_gives_the_trajectory_of_undemon_infer_odometry(frames_f1_to_f12: Path, tiny_model_dir: Path,
                                                                tmp_path: Path) -> None:
    """Scored against the drive's own ground truth (the generator's poses/00.txt): --seq-dir and
    --pred of undemon-infer's poses give the same figures, and each figure is the one numpy gives
    here from the poses and from the pose network run window by window."""
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.image import read_image
    from undemon.runtime.motion import PoseNetSource

    gt = frames_f1_to_f12.parent / "poses" / "00.txt"
    G = read_kitti_poses(gt)
    assert G.shape == (FRAMES, 4, 4) and np.linalg.norm(G[-1, :3, 3]) > 1.0  # the car moves
    res = run(infer_main, "odometry", frames_f1_to_f12, "--out", tmp_path / "odo", "--model", tiny_model_dir,
              "--method", "network")  # the pose network's windows: SfMLearner's form below
    assert res.exit_code == 0, res.output
    P = read_kitti_poses(tmp_path / "odo" / "poses_kitti.txt")
    assert P.shape == (FRAMES, 4, 4)  # the hidden file is not a frame
    figures, outputs = {}, {}
    for name, source in (("seq", ["--seq-dir", frames_f1_to_f12, "--model", tiny_model_dir, "--method", "network"]),
                         ("pred", ["--pred", tmp_path / "odo" / "poses_kitti.txt"])):
        res = run(eval_main, "pose", "--gt", gt, "--seq", "d", *source, "--json", tmp_path / f"{name}.json")
        assert res.exit_code == 0, res.output
        figures[name] = json.loads((tmp_path / f"{name}.json").read_text())["sequences"]["d"]
        outputs[name] = res.output
    seq, pred = figures["seq"], figures["pred"]
    assert seq["num_frames"] == pred["num_frames"] == FRAMES
    assert "ATE win m" in outputs["seq"] and "ATE win m" not in outputs["pred"]
    # the reference: the whole trajectory rigidly aligned, and the chained trajectory's 3-frame windows
    ate = _ate_se3(G[:, :3, 3], P[:, :3, 3])
    assert ate > 1e-3  # a random-weight model: far from the truth, so agreeing figures mean something
    rel = [[np.linalg.inv(T[k]) @ T[k + j] for j in range(3)] for T in (G, P) for k in range(FRAMES - 2)]
    g_rel, p_rel = rel[:FRAMES - 2], rel[FRAMES - 2:]
    snip = np.mean([_window_ate([a[:3, 3] for a in gw], [b[:3, 3] for b in pw]) for gw, pw in zip(g_rel, p_rel)])
    for m in (seq, pred):
        assert m["ate_se3_rmse_m"] == pytest.approx(ate, rel=1e-6, abs=1e-9)
        assert m["ate_snippet_m"] == pytest.approx(snip, rel=1e-6)
    assert seq["rpe_trans_rmse_m"] == pytest.approx(pred["rpe_trans_rmse_m"], rel=1e-9)
    # SfMLearner's form: each window scored with the network's own prediction for it
    source = PoseNetSource(ModelBundle.load(tiny_model_dir, need=("pose",)))
    files = sorted(frames_f1_to_f12.glob("f*.png"), key=lambda f: int(f.stem[1:]))
    prepared = [source.prepare(read_image(f)) for f in files]
    c = source.target_index
    sfm = []
    for k, gw in enumerate(g_rel):
        rel_pred = source.relative_poses(prepared[k:k + 3])  # T_{c->j}, j != c in time order
        T = [*rel_pred[:c], np.eye(4), *rel_pred[c:]]
        window = [T[0] @ np.linalg.inv(t) for t in T]  # camera j in camera 0's frame
        sfm.append(_window_ate([a[:3, 3] for a in gw], [b[:3, 3] for b in window]))
    assert seq["ate_snippet_sfm_m"] == pytest.approx(float(np.mean(sfm)), rel=1e-5)
    # the two references differ by more than 10x the tolerance each figure was matched with, so the
    # matches above tell the per-window form from the chained one (0.1-1% apart on this random model)
    assert abs(float(np.mean(sfm)) - snip) > 1e-4 * snip
    assert "ate_snippet_sfm_m" not in pred  # a pose file holds no per-window predictions


@pytest.fixture(scope="module")
def raw_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from undemon.data.synth import generate

    root = tmp_path_factory.mktemp("synth_raw")
    generate(root, layout="raw", sequences=1, frames=4, height=128, width=256, seed=2)
    return root


def test_eval_depth_reads_the_folder_undemon_infer_depth_writes(raw_drive: Path, tiny_model_dir: Path,
                                                                 tmp_path: Path) -> None:
    split = raw_drive / "splits" / "test_files.txt"
    images = raw_drive / "2000_01_01" / "2000_01_01_drive_0000_sync" / "image_02" / "data"
    res = run(infer_main, "depth", images, "--out", tmp_path / "pred", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    assert "calib_cam_to_cam.txt" in res.output  # the drive's calibration: the camera eval uses too
    common = ["--data", raw_drive, "--split", split, "--gt-source", "png", "--velodyne-offset", "0"]
    res = run(eval_main, "depth", *common, "--model", tiny_model_dir, "--json", tmp_path / "model.json")
    assert res.exit_code == 0, res.output
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "pred", "--json", tmp_path / "folder.json")
    assert res.exit_code == 0, res.output
    model = json.loads((tmp_path / "model.json").read_text())
    folder = json.loads((tmp_path / "folder.json").read_text())
    assert folder["num_images"] == model["num_images"] == 4
    for key in ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1"):
        assert folder[key] == pytest.approx(model[key], rel=1e-4), key
    # the same maps stacked into one file: *_depth.npy is read as metres, any name with --pred-kind depth
    maps = np.stack([np.load(tmp_path / "pred" / f"{i:010d}_depth.npy") for i in range(4)])
    np.save(tmp_path / "all_depth.npy", maps)
    np.save(tmp_path / "stack.npy", maps)
    for pred, extra in ((tmp_path / "all_depth.npy", []), (tmp_path / "stack.npy", ["--pred-kind", "depth"])):
        res = run(eval_main, "depth", *common, "--pred", pred, *extra, "--json", tmp_path / "s.json")
        assert res.exit_code == 0, res.output
        assert json.loads((tmp_path / "s.json").read_text())["abs_rel"] == pytest.approx(folder["abs_rel"], rel=1e-6)
    # the folder's maps read as disparities would be nonsense: refused
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "pred", "--pred-kind", "disp")
    one_line_error(res, 2, "holds depths")
    (tmp_path / "pred" / "0000000002_depth.npy").unlink()
    one_line_error(run(eval_main, "depth", *common, "--pred", tmp_path / "pred"), 2, "0000000002_depth.npy",
                   "1 of 4")


def test_eval_depth_refuses_the_predictions_of_another_drive(tmp_path: Path, tiny_model_dir: Path) -> None:
    """KITTI names every drive's frames alike: undemon-infer depth's folder of drive 0 holds the very
    file names that the split of drive 1 asks for. The record of each prediction's image makes
    undemon-eval depth refuse it in one line naming the file; drive 1's own folder is scored, and a
    folder without records (an older undemon-infer) is scored by name, with a note."""
    from undemon.data.synth import generate
    from undemon.formats.prediction_source import SOURCES_DIR

    root = tmp_path / "raw"
    generate(root, layout="raw", sequences=2, frames=2, height=128, width=256, seed=2, photos=False)
    split = root / "splits" / "test_files.txt"
    drive = root / "2000_01_01" / "2000_01_01_drive_{}_sync" / "image_02" / "data"
    assert {line.split()[0] for line in split.read_text().splitlines()} == {"2000_01_01/2000_01_01_drive_0001_sync"}
    common = ["--data", root, "--split", split, "--gt-source", "png", "--velodyne-offset", "0"]
    for k in ("0000", "0001"):
        res = run(infer_main, "depth", str(drive).format(k), "--out", tmp_path / k, "--model", tiny_model_dir)
        assert res.exit_code == 0, res.output
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "0000", "--json", tmp_path / "wrong.json")
    one_line_error(res, 2, f"{tmp_path / '0000' / '0000000000_depth.npy'}: predicted from "
                           f"{Path(str(drive).format('0000')).resolve() / '0000000000.png'}, not from the split's "
                           "image "
                           f"{Path(str(drive).format('0001')) / '0000000000.png'}")
    assert not (tmp_path / "wrong.json").exists()
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "0001", "--json", tmp_path / "right.json")
    assert res.exit_code == 0 and "note:" not in res.output, res.output
    shutil.rmtree(tmp_path / "0000" / SOURCES_DIR)  # as an older undemon-infer depth wrote it
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "0000")
    assert res.exit_code == 0, res.output
    assert [ln for ln in res.stderr.splitlines() if ln.startswith("note:")] == [
        f"note: {tmp_path / '0000'}: 2 of 2 predictions carry no record of the image they were predicted from "
        "(written by an older undemon-infer depth): matched by file name only"]


def test_a_folder_cannot_serve_a_split_with_repeated_image_names(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="0000000005 in two folders"):
        folder_predictor(tmp_path, ["0000000005", "0000000006", "0000000005"])


def test_seq_dir_with_another_frame_count_is_refused_before_the_run(frames_f1_to_f12: Path,
                                                                    tmp_path: Path) -> None:
    """The frame count is checked before the model is opened (here: a folder that does not exist)."""
    lines = [" ".join(["1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1", f"{i}"]) + "\n" for i in range(5)]
    gt = tmp_path / "gt.txt"
    gt.write_text("".join(lines))
    res = run(eval_main, "pose", "--gt", gt, "--seq-dir", frames_f1_to_f12, "--model", tmp_path / "no_model")
    one_line_error(res, 2, f"{gt}: 5 poses, but {frames_f1_to_f12} has {FRAMES} frames")
