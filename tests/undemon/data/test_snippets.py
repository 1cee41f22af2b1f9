"""StereoSnippets over several rigs: each sample keeps its own snippet's camera and baseline."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from undemon.data.kitti_layout import odometry_snippets
from undemon.data.snippets import StereoSnippets
from undemon.formats import write_odometry_calib


def _sequence(root: Path, name: str, fx: float, baseline: float, frames: int = 3, cx: float = 100.0) -> None:
    seq = root / "sequences" / name
    rng = np.random.default_rng(int(name))
    for cam in ("image_2", "image_3"):
        (seq / cam).mkdir(parents=True)
        for i in range(frames):
            cv2.imwrite(str(seq / cam / f"{i:06d}.png"), rng.integers(0, 256, (64, 200, 3), dtype=np.uint8))
    P2 = np.array([[fx, 0, cx, 0], [0, fx, 32.0, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -fx * baseline
    write_odometry_calib(seq / "calib.txt", P2, P2, P2, P3, np.eye(4))


def test_each_sample_has_its_snippets_camera_and_the_rig_is_the_median(tmp_path: Path) -> None:
    rigs = {"00": (700.0, 0.50), "01": (720.0, 0.54), "02": (710.0, 0.60)}
    for name, (fx, b) in rigs.items():
        _sequence(tmp_path, name, fx, b)
    sources = odometry_snippets(tmp_path, 3, sequences=list(rigs))
    data = StereoSnippets(sources, 128, 256)
    assert len(data) == 3
    seen = {}
    for i in range(len(data)):
        sample = data[i]
        seq = sources[i].left[0].parent.parent.name
        seen[seq] = (float(sample["K"][0, 0]), float(sample["baseline"]))
    for name, (fx, b) in rigs.items():
        np.testing.assert_allclose(seen[name], (fx * 256 / 200, b), rtol=1e-6)
    camera, baseline, distinct = data.rig_at_training_size()
    assert distinct == 3
    np.testing.assert_allclose([camera.fx, baseline], [710.0 * 256 / 200, 0.54], rtol=1e-9)
    assert (camera.width, camera.height) == (256, 128)
    assert "median of 3" in camera.source


def test_frame_cache_gives_the_same_samples_and_decodes_each_file_once(tmp_path: Path, monkeypatch) -> None:
    import undemon.data.snippets as snippets

    _sequence(tmp_path, "00", 700.0, 0.54, frames=5)
    sources = odometry_snippets(tmp_path, 3, sequences=["00"])
    plain = StereoSnippets(sources, 128, 256, augment=True, seed=3)
    cached = StereoSnippets(sources, 128, 256, augment=True, seed=3, cache_bytes=1 << 30)
    assert cached.cached and not plain.cached
    assert not StereoSnippets(sources, 128, 256, cache_bytes=100).cached  # does not fit: off
    reads = []
    real = snippets.read_rgb
    monkeypatch.setattr(snippets, "read_rgb", lambda p: reads.append(p) or real(p))
    for epoch in range(2):
        plain.set_epoch(epoch)
        cached.set_epoch(epoch)
        for i in range(len(plain)):
            a, b = plain[i], cached[i]
            for key in ("left", "right", "K"):
                np.testing.assert_array_equal(a[key].numpy(), b[key].numpy())
    plain_reads = 2 * len(plain) * 6
    assert len(reads) == plain_reads + 10  # the cached set read each of its 10 files once


def test_flip_about_the_principal_point_keeps_an_off_centre_camera(tmp_path: Path) -> None:
    """With the centre flip, a flipped sample's cx is W - 1 - cx; about the principal point it stays
    within half a pixel of cx. The draws are the same: the same samples flip, the others are equal."""
    _sequence(tmp_path, "00", 700.0, 0.54, frames=12, cx=80.0)
    sources = odometry_snippets(tmp_path, 3, sequences=["00"])
    centre = StereoSnippets(sources, 128, 256, augment=True, seed=1)
    principal = StereoSnippets(sources, 128, 256, augment=True, seed=1, flip_about="principal-point")
    cx = sources[0].camera.scaled(256, 128).cx
    flips = 0
    for i in range(len(centre)):
        a, b = centre[i], principal[i]
        if float(a["K"][0, 2]) == np.float32(cx):  # not flipped: the same sample
            for key in ("left", "right", "K"):
                np.testing.assert_array_equal(a[key].numpy(), b[key].numpy())
            continue
        flips += 1
        assert abs(float(a["K"][0, 2]) - (255 - cx)) < 1e-4
        assert abs(float(b["K"][0, 2]) - cx) <= 0.5
        axis = round(2 * cx)
        np.testing.assert_array_equal(b["left"].numpy()[..., 10], a["left"].numpy()[..., 255 - axis + 10])
    assert 0 < flips < len(centre)
