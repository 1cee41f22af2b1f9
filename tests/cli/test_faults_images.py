"""Bad and odd image inputs for every command that reads images: a one-line error naming the file,
exit code 2 and no partial output; odd but valid images (2x1, gray, RGBA, 16-bit, EXIF-rotated,
mixed sizes) give outputs of the right shape; ``--skip-bad`` skips and reports.

Infer depth / odometry / export --check-image / eval pose --seq-dir run in-process through click's
runner (the library path); one subprocess checks that stderr holds only our line (no libpng
chatter) for a truncated PNG.
"""

from __future__ import annotations

import re
import struct
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error as _one_line_error
from cli_checks import run as _run
from undemon.atomic import is_temp_file
from undemon.cli.export import main as export_main
from undemon.cli.infer import main as infer_main
from undemon.errors import BadInputError
from undemon.formats import read_kitti_poses
from undemon.formats.image_check import MAX_IMAGE_PIXELS
from undemon.runtime.image import read_image

OUTPUTS = ("_depth.npy", "_disp.jpg")  # the default --save


def _no_leftovers(folder: Path) -> None:
    if folder.is_dir():
        assert not [p for p in folder.rglob("*") if is_temp_file(p)], "temporary files left"


def _texture(h: int, w: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 256, (max(h // 8, 1), max(w // 8, 1), 3), dtype=np.uint8)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def exif_jpeg(bgr: np.ndarray, orientation: int) -> bytes:
    """JPEG bytes of ``bgr`` with an EXIF APP1 segment (big-endian TIFF, one IFD0 entry: Orientation)."""
    jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes()
    entry = struct.pack(">HHIHH", 0x0112, 3, 1, orientation, 0)  # tag, SHORT, count 1, value, pad
    tiff = b"MM\x00\x2a" + struct.pack(">I", 8) + struct.pack(">H", 1) + entry + struct.pack(">I", 0)
    payload = b"Exif\x00\x00" + tiff
    return jpeg[:2] + b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload + jpeg[2:]


@pytest.fixture(scope="module")
def bad(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """name -> a bad image file (each alone in its folder, so folder runs see only it)."""
    root = tmp_path_factory.mktemp("bad_images")
    good_png = cv2.imencode(".png", _texture(64, 96, 0))[1].tobytes()
    good_jpg = cv2.imencode(".jpg", _texture(64, 96, 1))[1].tobytes()
    files = {
        "text.png": b"I am a text file, not an image\n",
        "zero.png": b"",
        "truncated.png": good_png[: len(good_png) // 2],
        "truncated.jpg": good_jpg[: len(good_jpg) // 2],
        "no_iend.png": good_png[:-12],
        "crc.png": good_png[:24] + bytes([good_png[24] ^ 0x01]) + good_png[25:],  # a bit of IHDR flipped
        "garbage.png": b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4,
        "garbage.jpg": b"\xff\xd8\xff" + bytes(range(255, -1, -1)) * 4,
    }
    out = {}
    for name, data in files.items():
        folder = root / name.replace(".", "_")
        folder.mkdir()
        (folder / name).write_bytes(data)
        out[name] = folder / name
    return out


@pytest.mark.parametrize("name, problem", [
    ("text.png", "not a readable image"),
    ("zero.png", "empty (0 bytes)"),
    ("truncated.png", "truncated PNG"),
    ("truncated.jpg", "truncated JPEG"),
    ("no_iend.png", "truncated PNG"),
    ("crc.png", "corrupt PNG (CRC mismatch"),
    ("garbage.png", "PNG"),
    ("garbage.jpg", "JPEG"),
])
def test_unreadable_image_is_one_line_exit_2_and_writes_nothing(bad: dict[str, Path], name: str, problem: str,
                                                                tiny_model_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    for target in (bad[name], bad[name].parent):  # the file, and the folder holding it
        res = _run(infer_main, "depth", target, "--out", out, "--model", tiny_model_dir)
        _one_line_error(res, 2, name, problem)
        assert not out.exists(), "a failed run left its output folder"  # created only for a first output
    with pytest.raises(BadInputError, match=re.escape(problem)):
        read_image(bad[name])


def test_missing_and_empty_inputs(tiny_model_dir: Path, tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "readme.txt").write_text("no images here")
    (tmp_path / "notes" / ".hidden.png").write_bytes(b"")
    out = tmp_path / "out"
    cases = [
        ((tmp_path / "missing.png",), "missing.png: input not found"),
        ((tmp_path / "empty",), "empty: folder holds no images"),
        ((tmp_path / "notes",), "notes: folder holds no images"),
        ((str(tmp_path / "*.jpg"),), "pattern matches no images"),
    ]
    for paths, message in cases:
        _one_line_error(_run(infer_main, "depth", *paths, "--out", out, "--model", tiny_model_dir), 2, message)
    for seq, message in ((tmp_path / "missing", "sequence folder not found"),
                         (tmp_path / "empty", "holds no frames"), (tmp_path / "notes", "holds no frames")):
        _one_line_error(_run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir), 2, message)
    video = tmp_path / "clip.mp4"
    video.write_text("not a video")
    _one_line_error(_run(infer_main, "depth", video, "--out", out, "--model", tiny_model_dir), 2,
                    "clip.mp4: not a readable video")
    (tmp_path / "empty.avi").write_bytes(b"")
    _one_line_error(_run(infer_main, "odometry", tmp_path / "empty.avi", "--out", out, "--model", tiny_model_dir),
                    2, "empty.avi: video file is empty")
    assert not out.exists() or not [p for p in out.iterdir() if not p.name.startswith(".")]


def test_oversized_image_is_refused_from_its_header(tiny_model_dir: Path, tmp_path: Path) -> None:
    big = tmp_path / "big.png"
    big.write_bytes(cv2.imencode(".png", np.zeros((10000, 10000), np.uint8))[1].tobytes())
    assert big.stat().st_size < 1_000_000 and 10000 * 10000 > MAX_IMAGE_PIXELS  # a small file, a huge image
    res = _run(infer_main, "depth", big, "--out", tmp_path / "out", "--model", tiny_model_dir)
    _one_line_error(res, 2, "big.png", "10000x10000", "megapixel limit")
    assert not (tmp_path / "out" / "big_depth.npy").exists()


def test_odd_but_valid_images_give_outputs_at_their_size(tiny_model_dir: Path, tmp_path: Path) -> None:
    src = tmp_path / "in"
    src.mkdir()
    tex = _texture(90, 150, 3)
    cv2.imwrite(str(src / "one.png"), tex[:1, :2])  # the smallest the 128x256 network takes (runtime.image)
    cv2.imwrite(str(src / "gray.png"), tex[:, :, 0])
    cv2.imwrite(str(src / "rgba.png"), np.dstack([tex, np.full(tex.shape[:2], 7, np.uint8)]))
    cv2.imwrite(str(src / "deep.png"), tex.astype(np.uint16) * 257)
    cv2.imwrite(str(src / "strip.png"), _texture(3, 700, 4))  # extreme aspect ratio, other size: mixed sizes
    half = np.zeros((40, 80, 3), np.uint8)
    half[:, :40] = 255  # left half white
    (src / "rotated.jpg").write_bytes(exif_jpeg(half, 6))  # EXIF orientation 6: rotate 90 degrees clockwise
    out = tmp_path / "out"
    res = _run(infer_main, "depth", src, "--out", out, "--model", tiny_model_dir, "--save", "npy,depth16,color")
    assert res.exit_code == 0, res.output
    assert "depth: 6 images" in res.output
    shapes = {"one": (1, 2), "gray": (90, 150), "rgba": (90, 150), "deep": (90, 150), "strip": (3, 700),
              "rotated": (80, 40)}
    for stem, shape in shapes.items():
        depth = np.load(out / f"{stem}_depth.npy")
        assert depth.shape == shape and depth.dtype == np.float32, stem
        assert cv2.imread(str(out / f"{stem}_depth.png"), cv2.IMREAD_UNCHANGED).shape == shape
        assert cv2.imread(str(out / f"{stem}_disp.jpg")).shape == (*shape, 3)
    _no_leftovers(out)


def test_exif_orientation_is_applied_like_opencv_imread(tmp_path: Path) -> None:
    half = np.zeros((40, 80, 3), np.uint8)
    half[:, :40] = 255
    path = tmp_path / "rotated.jpg"
    path.write_bytes(exif_jpeg(half, 6))
    ours = read_image(path)
    assert ours.shape == (80, 40, 3)
    assert ours[:30].min() > 200 and ours[-30:].max() < 50  # the white left half is now on top
    imread = cv2.imread(str(path))  # OpenCV's imread applies EXIF orientation by default ...
    assert imread.shape == (80, 40, 3)
    np.testing.assert_array_equal(ours, imread[:, :, ::-1])
    assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).shape == (40, 80, 3)  # ... IMREAD_UNCHANGED does not
    path.write_bytes(exif_jpeg(half, 1))  # orientation 1: as stored
    assert read_image(path).shape == (40, 80, 3)


def test_skip_bad_reports_skips_and_keeps_going(bad: dict[str, Path], tiny_model_dir: Path, tmp_path: Path) -> None:
    src = tmp_path / "mixed"
    src.mkdir()
    cv2.imwrite(str(src / "a.png"), _texture(64, 96, 5))
    cv2.imwrite(str(src / "c.png"), _texture(80, 60, 6))
    for name in ("text.png", "truncated.jpg", "zero.png"):
        (src / f"b_{name}").write_bytes(bad[name].read_bytes())
    out = tmp_path / "out"
    res = _run(infer_main, "depth", src, "--out", out, "--model", tiny_model_dir)  # without: stops at the first
    _one_line_error(res, 2, "b_text.png", "not a readable image")
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [f"a{s}" for s in OUTPUTS]
    res = _run(infer_main, "depth", src, "--out", out, "--model", tiny_model_dir, "--skip-bad")
    assert res.exit_code == 0, res.output
    skipped = [ln for ln in res.output.splitlines() if ln.startswith("skipped: ")]
    assert len(skipped) == 3 and all(str(src) in ln for ln in skipped)
    assert "depth: 2 images" in res.output and "3 skipped (bad input)" in res.output
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted(
        f"{stem}{s}" for stem in ("a", "c") for s in OUTPUTS)
    res = _run(infer_main, "depth", src / "b_text.png", src / "b_zero.png", "--out", tmp_path / "o2",
               "--model", tiny_model_dir, "--skip-bad")
    _one_line_error(res, 2, "no readable input: all 2 skipped")
    _no_leftovers(out)


@pytest.fixture(scope="module")
def frames(tmp_path_factory: pytest.TempPathFactory) -> list[bytes]:
    """PNG bytes of 6 textured 128x256 frames."""
    return [cv2.imencode(".png", _texture(128, 256, 20 + i))[1].tobytes() for i in range(6)]


def _sequence(root: Path, frames: list[bytes], replace: dict[int, bytes] | None = None) -> Path:
    seq = root / "image_2"
    seq.mkdir(parents=True)
    for i, data in enumerate(frames):
        (seq / f"{i:06d}.png").write_bytes((replace or {}).get(i, data))
    return root


def test_odometry_bad_frame_mid_sequence_names_it_and_keeps_the_poses_so_far(frames: list[bytes], bad: dict,
                                                                             tiny_model_dir: Path,
                                                                             tmp_path: Path) -> None:
    seq = _sequence(tmp_path / "seq", frames, {4: bad["truncated.png"].read_bytes()})
    out = tmp_path / "out"
    res = _run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir, "--depth")
    _one_line_error(res, 2, "000004.png", "truncated PNG")
    poses = read_kitti_poses(out / "poses_kitti.txt.partial")  # frames 0..2 were determined before frame 4
    assert 1 <= len(poses) <= 4 and np.allclose(poses[0], np.eye(4)) and np.isfinite(poses).all()
    assert not (out / "poses_kitti.txt").exists()  # incomplete: the name says so
    assert f"stopped early: the poses of the first {len(poses)} frames" in res.output
    _no_leftovers(out)


def test_odometry_mixed_sizes_and_too_few_frames(frames: list[bytes], tiny_model_dir: Path, tmp_path: Path) -> None:
    other = cv2.imencode(".png", _texture(100, 200, 9))[1].tobytes()
    seq = _sequence(tmp_path / "mixed", frames, {3: other})
    res = _run(infer_main, "odometry", seq, "--out", tmp_path / "o1", "--model", tiny_model_dir)
    _one_line_error(res, 2, "000003", "200x100", "256x128", "mixed sizes")
    short = _sequence(tmp_path / "short", frames[:2])
    res = _run(infer_main, "odometry", short, "--out", tmp_path / "o2", "--model", tiny_model_dir)
    _one_line_error(res, 2, f"{short}: 2 frames: the pose model needs at least 3")
    assert not (tmp_path / "o2").exists()  # refused before any output


def test_eval_seq_dir_and_export_check_image_name_the_bad_file(frames: list[bytes], bad: dict, tiny_model_dir: Path,
                                                               tiny_checkpoint: Path, tmp_path: Path) -> None:
    from undemon.cli.evaluate import main as eval_main
    from undemon.formats import write_kitti_poses

    seq = _sequence(tmp_path / "seq", frames, {2: bad["text.png"].read_bytes()})
    gt = tmp_path / "gt.txt"
    write_kitti_poses(gt, np.tile(np.eye(4), (len(frames), 1, 1)))
    res = _run(eval_main, "pose", "--gt", gt, "--seq-dir", seq, "--model", tiny_model_dir)
    _one_line_error(res, 2, "000002.png", "not a readable image")
    res = _run(export_main, tiny_checkpoint, "--out", tmp_path / "export", "--check-image", bad["truncated.jpg"])
    _one_line_error(res, 2, "truncated.jpg", "truncated JPEG")
    assert not (tmp_path / "export").exists()  # nothing exported, no empty folder


def test_stderr_is_only_our_line_for_a_truncated_png(bad: dict[str, Path], tiny_model_dir: Path,
                                                     tmp_path: Path) -> None:
    """A real process: libpng / OpenCV must not add their own lines (``libpng error: ...``)."""
    proc = subprocess.run([sys.executable, "-m", "undemon.cli.infer", "depth", str(bad["truncated.png"]),
                           str(bad["crc.png"]), "--out", str(tmp_path / "out"), "--model", str(tiny_model_dir),
                           "--skip-bad"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith("error: no readable input: all 2 skipped")
    assert [ln for ln in lines if not ln.startswith(("backend: ", "skipped: ", "error: ", "depth"))] == [], proc.stderr
    assert "libpng" not in proc.stderr and "Traceback" not in proc.stderr
