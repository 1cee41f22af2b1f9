"""runtime/sources.py: each frame source yields the right frames, in order, with its input's camera."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from undemon.camera import Camera
from undemon.cli.synth import main as synth_main
from undemon.errors import BadInputError
from undemon.runtime import intrinsics
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.sources import (
    CameraRule,
    Folder,
    FrameFolder,
    Glob,
    ImageFile,
    Inputs,
    KittiSequence,
    PlainRig,
    VideoFile,
    open_source,
)

TRAINING = Camera(180.0, 175.0, 127.0, 63.0, 256, 128, source="model training camera")
RULE = CameraRule(None, TRAINING)


def _png(path: Path, h: int = 64, w: int = 128, seed: int = 0) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.random.default_rng(seed).integers(0, 255, (h, w, 3), dtype=np.uint8))
    return path


def _video(path: Path, n: int = 4, fps: float = 5.0) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (128, 64))
    for i in range(n):
        writer.write(np.full((64, 128, 3), 40 * i, np.uint8))
    writer.release()
    return path


@pytest.fixture(scope="module")
def synth(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("synth")
    for layout in ("raw", "plain"):
        result = CliRunner().invoke(synth_main, [str(root / layout), "--layout", layout, "--sequences", "1",
                                                 "--frames", "3", "--height", "128", "--width", "256"])
        assert result.exit_code == 0, result.output
    return root


def test_image_file_one_frame_named_by_its_stem_with_the_fitted_training_camera(tmp_path: Path) -> None:
    frames = list(ImageFile(_png(tmp_path / "a.png")).frames(RULE))
    assert [(f.name, f.path.name, f.index, f.timestamp, f.image, f.video_frame) for f in frames] == \
        [("a", "a.png", 0, None, None, False)]
    assert frames[0].read().shape == (64, 128, 3)
    cam = frames[0].camera.at(128, 64)
    assert (cam.fx, cam.width) == (90.0, 128) and cam.source.startswith("model training camera scaled")


def test_folder_natural_order_images_then_videos_and_glob_by_folder(tmp_path: Path) -> None:
    for name in ("f10.png", "f2.png", "f1.jpg", ".hidden.png"):
        _png(tmp_path / "d" / name)
    _video(tmp_path / "d" / "clip.avi", n=2)
    (tmp_path / "d" / "notes.txt").write_text("x")
    folder = Folder(tmp_path / "d")
    assert [i.path.name for i in folder.items()] == ["f1.jpg", "f2.png", "f10.png", "clip.avi"]
    assert [f.name for f in folder.frames(RULE)] == ["f1", "f2", "f10", "clip_000000", "clip_000001"]
    assert folder.decodes_in_order and folder.count() == 5
    glob = Glob(str(tmp_path / "d" / "f*.png"))
    assert [f.name for f in glob.frames(RULE)] == ["f2", "f10"] and not glob.decodes_in_order
    with pytest.raises(BadInputError, match="pattern matches no images"):
        Glob(str(tmp_path / "d" / "*.tif"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(BadInputError, match="folder holds no images"):
        Folder(tmp_path / "empty")


def test_inputs_keep_the_order_given_and_each_file_once(tmp_path: Path) -> None:
    a, b = _png(tmp_path / "a.png"), _png(tmp_path / "sub" / "b.png")
    inputs = Inputs([str(b), str(tmp_path / "sub"), str(tmp_path / "*.png"), str(a)])
    assert [i.path.name for i in inputs.items()] == ["b.png", "a.png"]
    with pytest.raises(BadInputError, match="missing.png: input not found"):
        Inputs([str(tmp_path / "missing.png")])


def test_video_frames_in_order_with_timestamps_and_one_camera(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    video = VideoFile(_video(tmp_path / "drive.avi", n=4, fps=5.0))
    calls = _count_searches(monkeypatch)
    frames = list(video.frames(RULE))
    assert [f.name for f in frames] == [f"drive_{i:06d}" for i in range(4)]
    assert [f.index for f in frames] == [0, 1, 2, 3] and all(f.video_frame for f in frames)
    assert [f.timestamp for f in frames] == pytest.approx([0.0, 0.2, 0.4, 0.6])
    assert [round(f.image.mean() / 40) for f in frames] == [0, 1, 2, 3]  # decoded, in the order written
    assert len(calls) == 1 and len({id(f.camera) for f in frames}) == 1  # the calibration searched once


def test_an_unreadable_video_raises_or_with_skip_bad_is_one_error_frame(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video")
    with pytest.raises(BadInputError, match="bad.mp4"):
        list(VideoFile(bad).frames(RULE))
    (frame,) = VideoFile(bad).frames(RULE, skip_bad=True)
    assert frame.error is not None and "bad.mp4" in str(frame.error) and frame.name == "bad"
    assert VideoFile(bad).count(skip_bad=True) == 1


def _count_searches(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    from undemon.formats import calib

    calls: list[Path] = []
    real = calib.find_calibration

    def counting(path: Path) -> Path | None:
        calls.append(Path(path))
        return real(path)

    monkeypatch.setattr(calib, "find_calibration", counting)
    return calls


def test_kitti_raw_drive_frames_and_its_calibration_once(synth: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    date = next((synth / "raw").glob("2*"))
    drive = next(d for d in date.iterdir() if d.is_dir())
    source = open_source(drive)
    assert isinstance(source, KittiSequence) and source.count() == 3
    calls = _count_searches(monkeypatch)
    frames = list(source.frames(RULE))
    assert [f.path.parent for f in frames] == [drive / "image_02" / "data"] * 3
    assert [f.name for f in frames] == sorted(f.name for f in frames) and [f.index for f in frames] == [0, 1, 2]
    cam = frames[0].camera.at(256, 128)
    assert cam.source == f"calibration file {(date / 'calib_cam_to_cam.txt').resolve()}"
    assert len(calls) == 1  # once per input, not once per frame
    flagged = list(source.frames(CameraRule(CameraFlags(fx=300.0), TRAINING)))[0].camera.at(256, 128)
    assert flagged.fx == 300.0 and "they win over the calibration file" in flagged.source


def test_plain_rig_left_frames_calib_yaml_and_times(synth: Path) -> None:
    rig = synth / "plain"
    source = open_source(rig)
    assert isinstance(source, PlainRig)
    frames = list(source.frames(RULE))
    assert [f.path for f in frames] == sorted((rig / "left").glob("*.png"))
    times = [float(line.split()[0]) for line in (rig / "times.txt").read_text().split("\n") if line.strip()]
    assert [f.timestamp for f in frames] == pytest.approx(times[:3])
    assert frames[0].camera.at(256, 128).source == f"calibration file {(rig / 'calib.yaml').resolve()}"


def test_a_plain_folder_of_frames_and_what_is_not_a_sequence(tmp_path: Path) -> None:
    for name in ("9.png", "10.png"):
        _png(tmp_path / "frames" / name)
    source = open_source(tmp_path / "frames")
    assert type(source) is FrameFolder and [f.name for f in source.frames(RULE)] == ["9", "10"]
    assert all(f.timestamp is None for f in source.frames(RULE))
    (tmp_path / "frames" / "times.txt").write_text("0.0\n")
    with pytest.raises(BadInputError, match="1 timestamp for 2 frames"):
        list(source.frames(RULE))
    with pytest.raises(BadInputError, match="sequence folder not found"):
        open_source(tmp_path / "nothing")
    with pytest.raises(BadInputError, match="not a folder of frames or a video file"):
        open_source(tmp_path / "frames" / "9.png")


def test_request_fields_are_named_by_the_caller() -> None:
    with pytest.raises(BadInputError, match=r"^fy/cx/cy need fx$"):
        CameraFlags(cy=3.0, name=lambda key: key)
    with pytest.raises(BadInputError, match=r"^--fy/--cx/--cy need --fx$"):
        CameraFlags(cy=3.0)
    with pytest.raises(BadInputError, match=r"\(cx/cy: pixels of the input image\)$"):
        CameraFlags(fx=5.0, cx=500.0, name=lambda key: key).camera(100, 50)
    assert intrinsics.flag_name("fx") == "--fx"
