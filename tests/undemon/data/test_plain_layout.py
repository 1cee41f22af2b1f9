"""A plain stereo folder as training data: snippets with each drive's own rig, and the checks that
refuse, before any training step, pairs that are not rectified, swapped, or miscounted."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error, run
from undemon.cli.train import main as train_main
from undemon.data.kitti_layout import find_snippets
from undemon.data.plain_layout import plain_drives, plain_snippets, training_notes
from undemon.data.stereo_checks import MAX_VERTICAL_OFFSET_PX, check_rectified
from undemon.errors import BadInputError

W, H = 512, 256  # a 1-degree roll moves the image's edges W/2 * tan(1 deg) = 4.5 px vertically


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """undemon-synth --layout plain: left/, right/, calib.yaml of 3 frames at 512x256."""
    from undemon.data.synth import generate

    out = tmp_path_factory.mktemp("plain") / "rig"
    generate(out, layout="plain", sequences=1, frames=3, height=H, width=W, seed=3, photos=False)
    return out


def _copy(rig: Path, dst: Path) -> Path:
    shutil.copytree(rig, dst)
    return dst


def _roll_right_frames(folder: Path, degrees: float) -> None:
    for f in sorted((folder / "right").glob("*.png")):
        image = cv2.imread(str(f))
        M = cv2.getRotationMatrix2D(((W - 1) / 2, (H - 1) / 2), degrees, 1.0)
        cv2.imwrite(str(f), cv2.warpAffine(image, M, (W, H), borderMode=cv2.BORDER_REFLECT))


def test_the_generators_plain_folder_trains_in_snippets_with_its_rig(rig: Path) -> None:
    assert sorted(p.name for p in rig.iterdir()) == ["calib.yaml", "depth", "left", "poses.txt", "right",
                                                     "synth.json", "times.txt"]
    found = check_rectified(plain_drives(rig)[0])
    assert abs(found.fit.shift_px) < 0.3 and found.edge_offset_px < 0.3  # rectified
    assert found.disparity_px > 1.0 and found.matches > 100  # right camera to the right
    snippets = find_snippets(rig, snippet=3)
    assert len(snippets) == 1 and [p.name for p in snippets[0].left] == ["000000.png", "000001.png", "000002.png"]
    assert snippets[0].baseline_m == pytest.approx(0.54)
    assert (snippets[0].camera.width, snippets[0].camera.height) == (W, H)
    assert find_snippets(rig, snippet=3, which="val") == []
    pairs = find_snippets(rig, snippet=2, frame_step=2)  # frames 0 and 2
    assert [[p.name for p in s.left] for s in pairs] == [["000000.png", "000002.png"]]
    assert [p.name for p in pairs[0].right] == ["000000.png", "000002.png"]


def test_a_right_camera_rolled_by_one_degree_is_refused_before_training(rig: Path, tmp_path: Path) -> None:
    rolled = _copy(rig, tmp_path / "rolled")
    _roll_right_frames(rolled, 1.0)
    with pytest.raises(BadInputError, match="not rectified") as err:
        plain_snippets(rolled)
    edge = float(str(err.value).split("degrees against the left (")[1].split(" px")[0])
    assert edge > MAX_VERTICAL_OFFSET_PX
    res = run(train_main, "--data", rolled, "--out", tmp_path / "run", "--height", 128, "--width", 256,
              "--width-mult", 0.0625, "--steps", 2)
    one_line_error(res, 2, "rolled: left and right frames are not rectified", "rectify them")
    assert not list((tmp_path / "run").glob("*.pt"))  # nothing trained


def test_swapped_and_miscounted_pairs_are_refused(rig: Path, tmp_path: Path) -> None:
    swapped = _copy(rig, tmp_path / "swapped")
    (swapped / "left").rename(swapped / "tmp")
    (swapped / "right").rename(swapped / "left")
    (swapped / "tmp").rename(swapped / "right")
    with pytest.raises(BadInputError, match="disparities point the wrong way .* left/ and right/ are swapped"):
        plain_snippets(swapped)
    short = _copy(rig, tmp_path / "short")
    (short / "right" / "000002.png").unlink()
    with pytest.raises(BadInputError, match="3 left frames but 2 right frames"):
        plain_snippets(short)
    small = _copy(rig, tmp_path / "small")
    image = cv2.imread(str(small / "right" / "000001.png"))
    cv2.imwrite(str(small / "right" / "000001.png"), image[:, : W // 2])
    with pytest.raises(BadInputError, match="000001.png: 256x256, but 000000.png is 512x256"):
        plain_snippets(small)


def test_fast_cameras_get_a_frame_step_note_and_drives_keep_their_own_rig(rig: Path, tmp_path: Path) -> None:
    assert training_notes(rig) == []  # the generator's 10 Hz
    two = tmp_path / "two"
    _copy(rig, two / "near")
    _copy(rig, two / "far")
    text = (two / "far" / "calib.yaml").read_text().replace("fps: 10", "fps: 30")
    (two / "far" / "calib.yaml").write_text(text.replace("baseline: 0.540000", "baseline: 0.120000"))
    notes = training_notes(two)
    assert len(notes) == 1 and "30 fps with --frame-step 1" in notes[0] and "--frame-step 3 gives 10 Hz" in notes[0]
    assert training_notes(two, frame_step=3) == []
    snippets = find_snippets(two, snippet=3)
    assert [s.left[0].parent.parent.name for s in snippets] == ["far", "near"]
    assert [s.baseline_m for s in snippets] == [pytest.approx(0.12), pytest.approx(0.54)]
    assert np.allclose(snippets[0].camera.matrix, snippets[1].camera.matrix)


def test_a_side_by_side_video_trains_and_runs_as_its_two_halves(rig: Path, tmp_path: Path,
                                                                  tiny_model_dir: Path) -> None:
    from undemon.cli.infer import main as infer_main
    from undemon.formats import find_calibration
    from undemon.runtime.inputs import VideoReader

    drive = tmp_path / "sbs"
    drive.mkdir()
    video = drive / "stereo.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (2 * W, H))
    pairs = [(cv2.imread(str(rig / "left" / f.name)), cv2.imread(str(rig / "right" / f.name)))
             for f in sorted((rig / "left").glob("*.png"))]
    for left, right in pairs:
        writer.write(np.hstack([left, right]))
    writer.release()
    (drive / "calib.yaml").write_text((rig / "calib.yaml").read_text() + "side_by_side: 1\n")
    snippets = find_snippets(drive, snippet=3)
    assert len(snippets) == 1 and snippets[0].camera.width == W  # one eye's half
    assert snippets[0].left[0].parent == drive / ".undemon-frames" / "stereo" / "left"
    left0 = cv2.imread(str(snippets[0].left[0]))
    assert left0.shape == (H, W, 3) and np.abs(left0.astype(int) - pairs[0][0]).mean() < 8  # MJPG, not exact
    assert np.abs(cv2.imread(str(snippets[0].right[0])).astype(int) - pairs[0][1]).mean() < 8
    stamp = (drive / ".undemon-frames" / "stereo" / "source.txt").stat().st_mtime_ns
    assert find_snippets(drive, snippet=3)[0].left == snippets[0].left  # split once, then reused
    assert (drive / ".undemon-frames" / "stereo" / "source.txt").stat().st_mtime_ns == stamp
    # the runtime reads the left half, with the rig's camera
    assert next(iter(VideoReader(video))).shape == (H, W, 3)
    assert find_calibration(video) == drive / "calib.yaml"
    res = run(infer_main, "depth", video, "--out", tmp_path / "depth", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    assert "sbs/calib.yaml" in res.output and np.load(tmp_path / "depth" / "stereo_000000_depth.npy").shape == (H, W)


def test_raw_frames_with_opencvs_calibration_are_rectified_once_before_training(rig: Path, tmp_path: Path) -> None:
    """The right camera rolled 1 degree and pitched 0.4 (its frames: the rectified ones seen through
    that rotation, K R K^-1), calibrated as stereoCalibrate leaves it: K1, D1, K2, D2, R, T."""
    from undemon.data.rectify import RECTIFIED
    from undemon.formats.stereo_calib import read_stereo_calibration

    raw = _copy(rig, tmp_path / "raw")
    cam = read_stereo_calibration(rig / "calib.yaml")
    K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1]])
    R = cv2.Rodrigues(np.array([np.radians(0.4), 0.0, np.radians(1.0)]))[0]
    for f in sorted((raw / "right").glob("*.png")):
        cv2.imwrite(str(f), cv2.warpPerspective(cv2.imread(str(f)), K @ R @ np.linalg.inv(K), (W, H)))
    (raw / "calib.yaml").unlink()
    fs = cv2.FileStorage(str(raw / "calib.xml"), cv2.FILE_STORAGE_WRITE)
    for key, value in (("K1", K), ("D1", np.zeros((1, 5))), ("K2", K), ("D2", np.zeros((1, 5))), ("R", R),
                       ("T", R @ np.array([[-0.54], [0.0], [0.0]]))):
        fs.write(key, value)
    fs.release()
    with pytest.raises(BadInputError, match="not rectified"):  # as they are
        check_rectified(plain_drives(raw)[0])
    assert "the frames are rectified first" in training_notes(raw)[0]
    snippets = plain_snippets(raw)
    assert snippets[0].left[0] == raw / RECTIFIED / "left" / "000000.png"
    assert snippets[0].baseline_m == pytest.approx(0.54, rel=1e-6)
    found = check_rectified(plain_drives(raw / RECTIFIED)[0])
    assert abs(found.fit.shift_px) < 0.5 and found.edge_offset_px < 0.5 and found.disparity_px > 1.0
    again = plain_snippets(raw)  # rectified once: the files are kept
    assert (raw / RECTIFIED / "source.txt").is_file() and again[0].left == snippets[0].left
