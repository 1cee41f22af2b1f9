"""runtime/bag.py: a ROS 2 bag as a frame source. Bags written with rosbags in both storage
formats, every supported encoding, frames equal to image files of the same pixels (and their depth
equal byte for byte), the recorded camera, and one line for each bad bag."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from ros_bags import (
    CAMERA,
    ENCODINGS,
    INFO_TOPIC,
    STAMP0_NS,
    STEP_NS,
    STORAGES,
    TOPIC,
    bag_file,
    reference_file,
    reference_image,
    sample_frames,
    write_bag,
)
from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats.image import read_image
from undemon.runtime import bag as bag_module
from undemon.runtime.bag import BagFrame, InputChain, RosBag, camera_info_beside, is_bag, with_bags
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.sources import CameraRule, ImageFile, Inputs

TRAINING = Camera(180.0, 175.0, 127.0, 63.0, 256, 128, source="model training camera")
RULE = CameraRule(None, TRAINING)


@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    return sample_frames(3)


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory, frames: list[np.ndarray]) -> dict[tuple[str, str], Path]:
    """(encoding, storage) -> a bag folder of the three frames."""
    root = tmp_path_factory.mktemp("bags")
    return {(enc, st): write_bag(root / f"rec_{enc}_{st}", frames, enc, st) for enc in ENCODINGS for st in STORAGES}


def _one_line(exc: pytest.ExceptionInfo, *needles: str) -> str:
    text = str(exc.value)
    assert "\n" not in text and "Traceback" not in text, text
    for needle in needles:
        assert needle in text, (needle, text)
    return text


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("encoding", ENCODINGS)
def test_frames_are_the_pixels_of_the_same_image_files(bags: dict, frames: list, tmp_path: Path, encoding: str,
                                                       storage: str) -> None:
    folder = bags[encoding, storage]
    got = list(RosBag(folder, TOPIC).frames(RULE))
    assert [f.name for f in got] == [f"{folder.name}_{i:06d}" for i in range(3)]
    for i, (frame, rgb) in enumerate(zip(got, frames)):
        assert isinstance(frame, BagFrame) and frame.video_frame and frame.path == folder and frame.index == i
        assert frame.stamp_ns == STAMP0_NS + i * STEP_NS and frame.timestamp == frame.stamp_ns / 1e9
        assert frame.frame_id == "cam_left" and frame.error is None
        expected = read_image(reference_file(tmp_path, i, rgb, encoding))
        np.testing.assert_array_equal(frame.image, expected)
        np.testing.assert_array_equal(frame.image, reference_image(rgb, encoding))
        assert frame.image.dtype == np.uint8 and frame.image.flags.writeable


@pytest.mark.parametrize("storage", STORAGES)
def test_a_single_storage_file_reads_as_its_folder(bags: dict, storage: str) -> None:
    folder = bags["rgb8", storage]
    file = bag_file(folder)
    assert is_bag(folder) and is_bag(file)
    a, b = list(RosBag(folder, TOPIC).frames(RULE)), list(RosBag(file, TOPIC).frames(RULE))
    assert [f.name for f in b] == [f"{file.stem}_{i:06d}" for i in range(3)] and b[0].path == file
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.image, y.image)
        assert x.stamp_ns == y.stamp_ns


def test_the_source_protocol(bags: dict) -> None:
    bag = RosBag(bags["png", "mcap"], TOPIC)
    assert bag.decodes_in_order is True and bag.count() == 3
    assert [(i.path, i.is_video) for i in bag.items()] == [(bags["png", "mcap"], True)]


@pytest.fixture(scope="module")
def estimator():
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator

    return DepthEstimator(ModelBundle.load(None, need=("disp",), threads=1, backend="onnxruntime", precision="fp32"))


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("encoding", ENCODINGS)
def test_depth_from_the_bag_equals_depth_from_image_files(bags: dict, frames: list, estimator, tmp_path: Path,
                                                          encoding: str, storage: str) -> None:
    """The bundled model on the bag's frames (its recorded camera) and on image files of the same
    pixels (the same camera as flags): the same depth, byte for byte."""
    from undemon.runtime.depth_job import run_depth_job

    folder = tmp_path / "files"
    for i, rgb in enumerate(frames):
        reference_file(folder, i, rgb, encoding)
    fx, fy, cx, cy = CAMERA
    run_depth_job(Inputs([folder]), tmp_path / "a", estimator, flags=CameraFlags(fx, fy, cx, cy), save=("npy",))
    lines: list[str] = []
    run_depth_job(with_bags([bags[encoding, storage]], TOPIC), tmp_path / "b", estimator, save=("npy",),
                  log=lines.append)
    assert any(line.startswith(f"camera: camera_info {INFO_TOPIC} recorded in ") for line in lines), lines
    stem = bags[encoding, storage].name
    for i in range(3):
        a = (tmp_path / "a" / f"f_{i:06d}_depth.npy").read_bytes()
        assert a == (tmp_path / "b" / f"{stem}_{i:06d}_depth.npy").read_bytes(), (encoding, storage, i)


def _camera(bag: RosBag, flags: CameraFlags | None = None) -> Camera:
    frame = next(iter(bag.frames(CameraRule(flags, TRAINING))))
    return frame.camera.at(frame.image.shape[1], frame.image.shape[0])


def test_the_recorded_camera_k_for_raw_images_p_for_rectified_ones(tmp_path: Path, frames: list) -> None:
    raw = _camera(RosBag(write_bag(tmp_path / "raw", frames[:1]), TOPIC))
    assert (raw.fx, raw.fy, raw.cx, raw.cy, raw.width, raw.height) == (*CAMERA, 256, 128)
    assert raw.source == f"camera_info {INFO_TOPIC} recorded in {tmp_path / 'raw'}"
    rect = write_bag(tmp_path / "rect", frames[:1], topic="/cam/left/image_rect_color")
    cam = _camera(RosBag(rect, "/cam/left/image_rect_color"))
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == pytest.approx((CAMERA[0] * 1.1, CAMERA[1] * 1.1, CAMERA[2] + 1,
                                                              CAMERA[3] + 1))


def test_flags_win_over_the_recorded_camera_and_say_so(tmp_path: Path, frames: list) -> None:
    cam = _camera(RosBag(write_bag(tmp_path / "b", frames[:1]), TOPIC), CameraFlags(fx=300.0))
    assert (cam.fx, cam.fy) == (300.0, 300.0)
    assert cam.source == (f"flags --fx/--fy/--cx/--cy (they win over camera_info {INFO_TOPIC} recorded in "
                          f"{tmp_path / 'b'})")


def test_camera_info_topics_beside_explicit_absent_and_resized(tmp_path: Path, frames: list) -> None:
    assert camera_info_beside("/cam/left/image_raw") == "/cam/left/camera_info"
    assert camera_info_beside("/cam/image_raw/compressed", compressed=True) == "/cam/camera_info"
    assert camera_info_beside("/image") == "/camera_info"
    other = write_bag(tmp_path / "other", frames[:1], info_topic="/calib/info")
    assert _camera(RosBag(other, TOPIC)).source.startswith("model training camera")  # nothing beside the images
    assert _camera(RosBag(other, TOPIC, "/calib/info")).source.startswith("camera_info /calib/info recorded in ")
    big = _camera(RosBag(write_bag(tmp_path / "big", frames[:1], info={"width": 512, "height": 256}), TOPIC))
    assert (big.fx, big.width) == (CAMERA[0] / 2, 256)  # recorded at twice the size: scaled
    unsized = _camera(RosBag(write_bag(tmp_path / "unsized", frames[:1], info={"width": 0, "height": 0}), TOPIC))
    assert (unsized.fx, unsized.width, unsized.height) == (CAMERA[0], 256, 128)
    flat = RosBag(write_bag(tmp_path / "flat", frames[:1], info={"width": 256, "height": 256}), TOPIC)
    with pytest.raises(BadInputError) as info:
        _camera(flat)
    _one_line(info, f"camera_info {INFO_TOPIC} recorded in", "is for 256x256 images but the image is 256x128")
    uncalibrated = write_bag(tmp_path / "zero", frames[:1], info={"camera": (0.0, 0.0, 0.0, 0.0)})
    assert _camera(RosBag(uncalibrated, TOPIC)).source.startswith("model training camera")
    with pytest.raises(BadInputError) as info:
        RosBag(uncalibrated, TOPIC, INFO_TOPIC).open()
    _one_line(info, "the camera is not calibrated")


def test_is_bag_and_with_bags(tmp_path: Path, bags: dict) -> None:
    png = reference_file(tmp_path / "imgs", 0, sample_frames(1)[0], "png")
    assert not is_bag(png) and not is_bag(tmp_path / "imgs") and not is_bag(tmp_path / "missing.mcap")
    plain = with_bags([png])
    assert isinstance(plain, Inputs)  # no bag: the inputs as before
    folder, single = bags["rgb8", "sqlite3"], bag_file(bags["mono8", "mcap"])
    chain = with_bags([png, folder, single, folder, png], TOPIC)
    assert isinstance(chain, InputChain) and chain.decodes_in_order and chain.count() == 7
    assert [(i.path, i.is_video) for i in chain.items()] == [(png, False), (folder, True), (single, True)]
    assert [type(p) for p in chain.parts] == [ImageFile, RosBag, RosBag]
    names = [f.name for f in chain.frames(RULE)]
    assert names == ["f_000000", *[f"{folder.name}_{i:06d}" for i in range(3)],
                     *[f"{single.stem}_{i:06d}" for i in range(3)]]


# bad bags: one line each


def test_topic_missing_unknown_or_of_another_type_lists_the_image_topics(tmp_path: Path, frames: list) -> None:
    folder = write_bag(tmp_path / "b", frames[:1], extra_topics=[("/cam/right/image_raw", "sensor_msgs/msg/Image"),
                                                                 ("/imu", "sensor_msgs/msg/Imu")])
    listed = "/cam/left/image_raw, /cam/right/image_raw"
    for topic, needle in ((None, "which image topic? Give one with --topic"), ("/cam/nope", "no topic /cam/nope"),
                          ("/imu", "topic holds sensor_msgs/msg/Imu, not images: /imu")):
        with pytest.raises(BadInputError) as info:
            with_bags([folder], topic)
        _one_line(info, str(folder), needle, listed)


def test_a_bag_without_image_topics(tmp_path: Path) -> None:
    folder = write_bag(tmp_path / "b", [np.zeros((4, 4, 3), np.uint8)], topic=None,
                       extra_topics=[("/imu", "sensor_msgs/msg/Imu")])
    with pytest.raises(BadInputError) as info:
        RosBag(folder, TOPIC).open()
    _one_line(info, f"{folder}: bag has no image topics", f"its topics: {INFO_TOPIC}, /imu")
    empty = write_bag(tmp_path / "empty", [], topic=None, info_topic=None)
    with pytest.raises(BadInputError) as info:
        RosBag(empty, TOPIC).open()
    _one_line(info, f"{empty}: bag has no image topics", "it has no topics")


def test_a_topic_without_messages(tmp_path: Path) -> None:
    folder = write_bag(tmp_path / "b", [], info_topic=None)
    with pytest.raises(BadInputError) as info:
        list(RosBag(folder, TOPIC).frames(RULE))
    _one_line(info, f"{folder}: topic {TOPIC} holds no messages")


@pytest.mark.parametrize("storage", STORAGES)
def test_truncated_empty_and_unreadable_bags(tmp_path: Path, bags: dict, storage: str) -> None:
    data = bag_file(bags["rgb8", storage]).read_bytes()
    suffix = ".mcap" if storage == "mcap" else ".db3"
    cases = {"truncated": data[: len(data) // 2], "empty": b"", "garbage": b"not a bag at all\n" * 10}
    for name, content in cases.items():
        path = tmp_path / f"{name}{suffix}"
        path.write_bytes(content)
        assert is_bag(path)
        with pytest.raises(BadInputError) as info:
            with_bags([path], TOPIC)
        _one_line(info, str(path), "bag file is empty" if name == "empty" else "not a readable ROS 2 bag")


def test_a_bag_folder_with_broken_metadata(tmp_path: Path) -> None:
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "metadata.yaml").write_text("::: not yaml\n")
    with pytest.raises(BadInputError) as info:
        with_bags([tmp_path / "b"], TOPIC)
    _one_line(info, f"{tmp_path / 'b'}: not a readable ROS 2 bag")


def test_an_unsupported_encoding_names_it_and_the_supported_ones(tmp_path: Path, frames: list) -> None:
    folder = write_bag(tmp_path / "b", frames[:1], raw_encoding="bayer_rggb8")
    with pytest.raises(BadInputError) as info:
        list(RosBag(folder, TOPIC).frames(RULE))
    _one_line(info, f"{folder}: b_000000: image encoding 'bayer_rggb8' is not supported",
              "Image rgb8, bgr8, mono8, mono16; CompressedImage jpeg, png")


def test_stamps_going_backwards_name_the_frame(tmp_path: Path, frames: list) -> None:
    folder = write_bag(tmp_path / "b", frames, stamps_ns=[STAMP0_NS, STAMP0_NS + STEP_NS, STAMP0_NS + STEP_NS // 2])
    got = []
    with pytest.raises(BadInputError) as info:
        for frame in RosBag(folder, TOPIC).frames(RULE):
            got.append(frame.name)
    assert got == ["b_000000", "b_000001"]
    _one_line(info, f"{folder}: b_000002: stamp", "is before the previous frame b_000001's", "go backwards")
    # with skip_bad the frame is skipped, the others go on
    skipped = list(RosBag(folder, TOPIC).frames(RULE, skip_bad=True))
    assert [f.error is None for f in skipped] == [True, True, False] and "go backwards" in str(skipped[2].error)


def test_row_padding_is_read_and_short_data_refused(tmp_path: Path, frames: list) -> None:
    padded = write_bag(tmp_path / "pad", frames[:1], "bgr8", pad=8)
    np.testing.assert_array_equal(next(iter(RosBag(padded, TOPIC).frames(RULE))).image, frames[0])
    from ros_bags import _typestore, image_message

    ts = _typestore()
    msg = image_message(ts, frames[0], "rgb8", STAMP0_NS)
    short = type(msg)(header=msg.header, height=msg.height, width=msg.width, encoding="rgb8", is_bigendian=0,
                      step=msg.step, data=msg.data[:-10])
    with pytest.raises(BadInputError) as info:
        bag_module._raw_image(short, "x: f")
    _one_line(info, "x: f: image data holds 98294 bytes", "needs step x height = 768 x 128")


def test_without_rosbags_one_line_says_how_to_install_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                         bags: dict) -> None:
    bag_module.ros_typestore.cache_clear()
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    try:
        with pytest.raises(BadInputError) as info:
            with_bags([bags["rgb8", "mcap"]], TOPIC)
        _one_line(info, "ROS 2 bags need the rosbags package: pip install \".[ros]\"")
    finally:
        bag_module.ros_typestore.cache_clear()
