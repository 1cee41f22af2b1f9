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

from undemon.cli.evaluate import main as eval_main
from undemon.cli.infer import main as infer_main
from undemon.errors import BadInputError
from undemon.eval.predictions import folder_predictor
from undemon.formats import read_kitti_poses
from cli_checks import one_line_error, run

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


def test_seq_dir_gives_the_trajectory_of_undemon_infer_odometry(frames_f1_to_f12: Path, tiny_model_dir: Path,
                                                                tmp_path: Path) -> None:
    res = run(infer_main, "odometry", frames_f1_to_f12, "--out", tmp_path / "odo", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    infer_poses = tmp_path / "odo" / "poses_kitti.txt"
    assert read_kitti_poses(infer_poses).shape == (FRAMES, 4, 4)  # the hidden file is not a frame
    res = run(eval_main, "pose", "--gt", infer_poses, "--seq-dir", frames_f1_to_f12, "--model", tiny_model_dir,
              "--json", tmp_path / "p.json")
    assert res.exit_code == 0, res.output
    seq = json.loads((tmp_path / "p.json").read_text())["sequences"]["poses_kitti"]
    assert seq["num_frames"] == FRAMES
    # the same frames in the same order through the same job: the same trajectory to the bit
    assert seq["ate_se3_rmse_m"] == pytest.approx(0.0, abs=1e-9)
    assert seq["rpe_trans_rmse_m"] == pytest.approx(0.0, abs=1e-9)
    assert seq["ate_snippet_m"] == pytest.approx(0.0, abs=1e-9)
    # the network's per-window predictions were kept: the SfMLearner form is there too
    assert isinstance(seq["ate_snippet_sfm_m"], float) and "ATE win m" in res.output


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
