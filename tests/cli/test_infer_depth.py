"""`undemon-infer depth` end to end on real files: formats, outputs, the depth formula, refusals."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort
import pytest
from click.testing import CliRunner

from undemon.cli.infer import main
from undemon.formats import read_depth_png, write_odometry_calib
from undemon.formats.prediction_source import SOURCES_DIR, read_source
from undemon.model_format import file_sha256

FX = 300.0


def _run(*args: object) -> object:
    return CliRunner().invoke(main, [str(a) for a in args])


def _texture(h: int, w: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 256, (max(h // 8, 1), max(w // 8, 1), 3), dtype=np.uint8)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def _reference_disparity(model_dir: Path, rgb_float: np.ndarray) -> np.ndarray:
    """Disparity (fraction of width) at the image's size, computed with a bare onnxruntime session."""
    h, w = rgb_float.shape[:2]
    sess = ort.InferenceSession(str(model_dir / "disp.onnx"), providers=["CPUExecutionProvider"])
    shrink = w > 256 or h > 128  # undemon.preprocess.resize: area when either side shrinks
    small = cv2.resize(rgb_float, (256, 128), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    d = sess.run(["disp"], {"image": small.transpose(2, 0, 1)[None].astype(np.float32)})[0][0, 0]
    return cv2.resize(d, (w, h), interpolation=cv2.INTER_LINEAR)


@pytest.fixture(scope="module")
def images(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, np.ndarray]]:
    """name -> (file, the RGB float image the network should see) for every supported format."""
    folder = tmp_path_factory.mktemp("imgs")
    rgb = _texture(150, 300, 0)
    files: dict[str, tuple[Path, np.ndarray]] = {}
    cv2.imwrite(str(folder / "colour.png"), rgb[:, :, ::-1])
    files["colour"] = (folder / "colour.png", rgb / 255.0)
    cv2.imwrite(str(folder / "photo.jpg"), _texture(200, 333, 1)[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])
    jpg = cv2.imread(str(folder / "photo.jpg"))[:, :, ::-1]  # what the decoder gives back
    files["photo"] = (folder / "photo.jpg", jpg / 255.0)
    gray = _texture(120, 260, 2)[:, :, 0]
    cv2.imwrite(str(folder / "gray.png"), gray)
    files["gray"] = (folder / "gray.png", np.repeat(gray[:, :, None], 3, 2) / 255.0)
    rgba = np.dstack([rgb[:90, :200, ::-1], np.full((90, 200), 128, np.uint8)])
    cv2.imwrite(str(folder / "alpha.png"), rgba)
    files["alpha"] = (folder / "alpha.png", rgb[:90, :200] / 255.0)
    deep = (_texture(128, 256, 3).astype(np.uint16) * 250)
    cv2.imwrite(str(folder / "deep16.png"), deep[:, :, ::-1])
    files["deep16"] = (folder / "deep16.png", deep / 65535.0)
    return files


def test_formats_outputs_and_depth_formula(images: dict, tiny_model_dir: Path, tmp_path: Path,
                                           tiny_spec: dict) -> None:
    folder = next(iter(images.values()))[0].parent
    out = tmp_path / "out"
    res = _run("depth", folder, "--out", out, "--model", tiny_model_dir, "--fx", FX, "--precision", "fp32",
               "--save", "npy,depth16,color")
    assert res.exit_code == 0, res.output
    assert res.output.splitlines()[0].startswith("backend: ") and "precision: fp32" in res.output
    assert "depth: 5 images, mean" in res.output and "ms per image" in res.output
    assert "camera: flags --fx/--fy/--cx/--cy" in res.output
    b = tiny_spec["baseline_m"]
    for name, (_path, rgb_float) in images.items():
        h, w = rgb_float.shape[:2]
        depth = np.load(out / f"{name}_depth.npy")
        assert depth.dtype == np.float32 and depth.shape == (h, w), name
        png = read_depth_png(out / f"{name}_depth.png")
        assert png.shape == (h, w)
        np.testing.assert_allclose(png, depth, atol=0.5 / 256 + 1e-6)  # metres x 256
        colour = cv2.imread(str(out / f"{name}_disp.jpg"), cv2.IMREAD_UNCHANGED)
        assert colour.shape == (h, w, 3) and colour.dtype == np.uint8
        # depth = f b / disparity_px with disparity_px = d * W_input (f: the flag, at input size)
        d = _reference_disparity(tiny_model_dir, rgb_float.astype(np.float32))
        tol = 2e-2 if name in ("colour", "photo", "gray", "alpha") else 1e-3  # uint8 resizes round to whole levels
        np.testing.assert_allclose(depth, FX * b / (d * w), rtol=tol, err_msg=name)
        assert np.isfinite(depth).all()
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [SOURCES_DIR] + [f"{n}{s}" for n in images for s in ("_depth.npy", "_depth.png", "_disp.jpg")])
    for name, (path, _) in images.items():  # the record of each input, for undemon-eval depth --pred
        assert read_source(out, name) == {"image": str(path.resolve()), "sha256": file_sha256(path)}


def test_flags_beat_calibration_beats_training_camera(tiny_model_dir: Path, tmp_path: Path) -> None:
    seq = tmp_path / "seq"
    (seq / "image_2").mkdir(parents=True)
    cv2.imwrite(str(seq / "image_2" / "000000.png"), _texture(128, 256, 5))
    P2 = np.array([[200.0, 0, 128, 0], [0, 200, 64, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -200.0 * 0.5
    write_odometry_calib(seq / "calib.txt", P2, P2, P2, P3, np.eye(4))
    runs = {}
    for label, extra in (("calib", []), ("flags", ["--fx", 400]), ("model", [])):
        src = seq / "image_2" / "000000.png"
        if label == "model":  # the same image away from its calibration file
            src = tmp_path / label / "000000.png"
            src.parent.mkdir()
            src.write_bytes((seq / "image_2" / "000000.png").read_bytes())
        res = _run("depth", src, "--out", tmp_path / f"out_{label}", "--model", tiny_model_dir, *extra)
        assert res.exit_code == 0, res.output
        runs[label] = (res.output, np.load(tmp_path / f"out_{label}" / "000000_depth.npy"))
    assert "camera: calibration file" in runs["calib"][0] and "calib.txt" in runs["calib"][0]
    # explicit --fx wins over the calibration file beside the image, and the camera line says which
    assert "camera: flags" in runs["flags"][0] and "win over the calibration file" in runs["flags"][0]
    assert "camera: model training camera scaled to 256x128" in runs["model"][0]
    np.testing.assert_allclose(runs["calib"][1] / runs["flags"][1], 200.0 / 400.0, rtol=1e-5)
    np.testing.assert_allclose(runs["model"][1] / runs["flags"][1], 180.0 / 400.0, rtol=1e-5)  # training fx


def test_video_glob_and_point_cloud(tiny_model_dir: Path, tmp_path: Path) -> None:
    video = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (160, 96))
    for i in range(3):
        writer.write(_texture(96, 160, 10 + i))
    writer.release()
    cv2.imwrite(str(tmp_path / "still.png"), _texture(60, 90, 7))
    res = _run("depth", video, str(tmp_path / "*.png"), "--out", tmp_path / "o", "--model", tiny_model_dir, "--ply")
    assert res.exit_code == 0, res.output
    assert "depth: 4 images" in res.output
    for i in range(3):
        assert np.load(tmp_path / "o" / f"clip_{i:06d}_depth.npy").shape == (96, 160)
    header = (tmp_path / "o" / "still.ply").read_bytes().split(b"end_header\n")[0].decode()
    assert "format binary_little_endian 1.0" in header and "element vertex 5400" in header  # 60 x 90 valid


def test_refuses_to_overwrite_inputs(tiny_model_dir: Path, tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), _texture(64, 64, 1))
    cv2.imwrite(str(tmp_path / "a_disp.jpg"), _texture(64, 64, 2))  # an input named like an output
    before = (tmp_path / "a_disp.jpg").read_bytes()
    res = _run("depth", tmp_path, "--out", tmp_path, "--model", tiny_model_dir)
    assert res.exit_code == 2 and "a_disp.jpg: is an input and would be overwritten" in res.output
    assert (tmp_path / "a_disp.jpg").read_bytes() == before and not (tmp_path / "a_depth.npy").exists()
    other = tmp_path / "b"
    other.mkdir()
    cv2.imwrite(str(other / "a.jpg"), _texture(64, 64, 3))
    res = _run("depth", tmp_path / "a.png", other / "a.jpg", "--out", tmp_path / "o", "--model", tiny_model_dir)
    assert res.exit_code == 2 and "would write the same outputs" in res.output
    res = _run("depth", tmp_path / "a.png", "--out", tmp_path, "--model", tiny_model_dir)  # beside: fine
    assert res.exit_code == 0 and (tmp_path / "a_depth.npy").is_file()


def test_errors_are_one_line_with_exit_codes(tiny_model_dir: Path, tmp_path: Path) -> None:
    good = tmp_path / "good.png"
    cv2.imwrite(str(good), _texture(64, 64, 1))
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a folder")
    res = _run("depth", good, "--out", blocker / "out", "--model", tiny_model_dir)
    assert res.exit_code == 3 and "cannot be written" in res.output
    cases = [
        ([tmp_path / "missing.png"], "missing.png: input not found"),
        ([tmp_path / "fake.png"], "fake.png: not a readable image"),
        ([good, "--model", tiny_model_dir / "pose.onnx"], "is the ego-motion model"),
        ([good, "--model", tmp_path / "nomodel"], "model folder not found"),
    ]
    (tmp_path / "fake.png").write_text("I am text")
    for args, message in cases:
        model = [] if "--model" in args else ["--model", tiny_model_dir]
        res = _run("depth", *args, "--out", tmp_path / "o2", *model)
        assert res.exit_code == 2, (args, res.output)
        assert message in res.output and "Traceback" not in res.output
        assert len([line for line in res.output.splitlines() if line.startswith("error:")]) == 1


def test_help_has_examples() -> None:
    for args in ([], ["depth"], ["odometry"]):
        res = _run(*args, "--help")
        assert res.exit_code == 0 and "Examples:" in res.output and "undemon-infer" in res.output


def test_save_chooses_the_outputs(tiny_model_dir: Path, tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), _texture(64, 96, 1))
    res = _run("depth", tmp_path / "a.png", "--out", tmp_path / "o", "--model", tiny_model_dir, "--save", "depth16")
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [SOURCES_DIR, "a_depth.png"]
    res = _run("depth", tmp_path / "a.png", "--out", tmp_path / "d", "--model", tiny_model_dir)
    # the default
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == [SOURCES_DIR, "a_depth.npy", "a_disp.jpg"]
    res = _run("depth", tmp_path / "a.png", "--out", tmp_path / "p", "--model", tiny_model_dir, "--save", "npy",
               "--ply")
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == [SOURCES_DIR, "a.ply", "a_depth.npy"]
    res = _run("depth", tmp_path / "a.png", "--out", tmp_path / "x", "--model", tiny_model_dir, "--save", "npy,tiff")
    assert res.exit_code == 2 and "error: --save: unknown output tiff" in res.output


def test_mirror_average_blends_the_mirrored_images_disparity(images: dict, tiny_model_dir: Path,
                                                             tmp_path: Path) -> None:
    """--mirror-average: the network's disparity blended with the mirrored image's, mirrored back."""
    from undemon.runtime.mirror import mirror_blend

    path, rgb = images["colour"]
    res = _run("depth", path, "--out", tmp_path / "m", "--model", tiny_model_dir, "--mirror-average",
               "--backend", "onnxruntime", "--save", "npy")
    assert res.exit_code == 0, res.output
    sess = ort.InferenceSession(str(tiny_model_dir / "disp.onnx"), providers=["CPUExecutionProvider"])
    x = cv2.resize(rgb, (256, 128), interpolation=cv2.INTER_AREA).transpose(2, 0, 1)[None].astype(np.float32)
    own = sess.run(["disp"], {"image": x})[0][0, 0]
    back = sess.run(["disp"], {"image": np.ascontiguousarray(x[..., ::-1])})[0][0, 0][:, ::-1]
    d = cv2.resize(mirror_blend(own, back), (300, 150), interpolation=cv2.INTER_LINEAR)
    fx = 180.0 * 300 / 256  # the training camera scaled to the image
    depth = np.load(tmp_path / "m" / "colour_depth.npy")
    np.testing.assert_allclose(depth, fx * 0.54 / (d * 300), rtol=1e-4)
    plain = _run("depth", path, "--out", tmp_path / "p", "--model", tiny_model_dir, "--backend", "onnxruntime",
                 "--save", "npy")
    assert plain.exit_code == 0 and not np.allclose(np.load(tmp_path / "p" / "colour_depth.npy"), depth, rtol=1e-3)
