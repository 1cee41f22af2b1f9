"""Backends and precisions: the choice of "auto", and the same answers as onnxruntime fp32.

Agreement is measured on the bundled (trained) model with the real sample images, against
onnxruntime fp32. Tolerances (disparity: mean and 99.9th-percentile relative difference over
the 163,840 pixels of 5 images; poses: 3-frame snippet of samples/sequence, metres and radians):

| backend x precision | disparity mean | disparity p99.9 | translation | rotation |
| --- | --- | --- | --- | --- |
| any fp32 | 1e-5 | 1e-4 | 1e-5 m | 1e-5 rad |
| OpenVINO bf16 | 0.5% | 5% | 1% of the step | 1e-3 rad |
| int8 | 2.5% | 25% | (no int8 pose file: it would drift, models/README.md) | |

Measured (mean / p99.9 / max): bf16 on Intel AMX 0.18% / - / 1.2%, on AMD Zen 5's AVX512-BF16
0.22% / 2.1% / 6.5%; int8 1.3% / 13% / 17% (Zen 5). The maximum is one pixel of 163,840, set by
the order in which the CPU's bf16 kernels sum (a 0.25 px error at 3.8 px of disparity on Zen 5),
so the tail is bounded by the 99.9th percentile (164 pixels) instead.

Tests that compare a run with onnxruntime fp32 pin the backend and precision they mean: "auto"
runs bf16 on a CPU with bf16 and fp32 on one without. ``ONEDNN_MAX_CPU_ISA=AVX2`` makes a newer
CPU look like an AVX2-only one to the runtime (``undemon.cpu``), so both kinds are tested on either.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from import_blocker import blocking_env
from undemon.errors import BadInputError, ModelError
from undemon.runtime.backends import choose, native_bf16, openvino_available
from undemon.runtime.bundle import ModelBundle, default_model_dir
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import read_image, to_network_input
from undemon.runtime.session import default_threads

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
AMX = frozenset({"amx_bf16", "amx_int8", "avx512_bf16", "avx512_vnni"})
ZEN4 = frozenset({"avx512_bf16", "avx512_vnni"})
AVX2 = frozenset({"avx2"})
needs_openvino = pytest.mark.skipif(not openvino_available(), reason="openvino is not installed")
#: (disparity mean, disparity 99.9th percentile) relative tolerance per precision
DISP_TOL = {"fp32": (1e-5, 1e-4), "bf16": (5e-3, 5e-2), "int8": (2.5e-2, 0.25)}
#: OpenVINO computes in bf16 only where the CPU has it natively; elsewhere (AVX2 only, e.g. AMD Zen 3,
#: or a newer CPU under ONEDNN_MAX_CPU_ISA=AVX2) a bf16 request runs fp32, so its answers equal fp32's
NATIVE_BF16 = native_bf16()


def test_auto_prefers_openvino_int8_then_bf16_then_fp32() -> None:
    c = choose(flags=AMX, openvino=True, has_int8_file=True)
    assert (c.backend, c.precision) == ("openvino", "int8") and "amx_int8" in c.reason
    c = choose(flags=AMX, openvino=True, has_int8_file=False)
    assert (c.backend, c.precision) == ("openvino", "bf16") and "amx_bf16" in c.reason
    assert choose(flags=ZEN4, openvino=True, has_int8_file=False).precision == "bf16"
    assert choose(flags=AVX2, openvino=True, has_int8_file=False).precision == "fp32"


def test_auto_without_openvino_is_onnxruntime_int8_or_fp32() -> None:
    c = choose(flags=AMX, openvino=False, has_int8_file=True)
    assert (c.backend, c.precision) == ("onnxruntime", "int8") and "openvino not installed" in c.reason
    assert choose(flags=AMX, openvino=False, has_int8_file=False).precision == "fp32"
    assert choose("onnxruntime", flags=AMX, openvino=True, has_int8_file=False).precision == "fp32"


def test_impossible_combinations_are_refused_with_a_reason() -> None:
    with pytest.raises(BadInputError, match="no bf16 path"):
        choose("onnxruntime", "bf16", flags=AMX, openvino=True)
    with pytest.raises(BadInputError, match="openvino package is not installed"):
        choose("openvino", flags=AMX, openvino=False)
    with pytest.raises(BadInputError, match="needs OpenVINO"):
        choose("auto", "bf16", flags=AMX, openvino=False)
    with pytest.raises(BadInputError, match="no int8 file"):
        choose("openvino", "int8", flags=AMX, openvino=True, has_int8_file=False)
    assert "no native bf16" in choose("openvino", "bf16", flags=AVX2, openvino=True).reason


def test_explicit_int8_without_the_file_is_a_model_error(tiny_model_dir: Path) -> None:
    with pytest.raises(ModelError, match="no disp_int8.onnx"):
        ModelBundle.load(tiny_model_dir, need=("disp",), precision="int8", backend="onnxruntime")


def _images() -> list[np.ndarray]:
    frames = sorted((SAMPLES / "sequence" / "image_2").glob("*.png"))[:4]
    return [read_image(p) for p in [SAMPLES / "street.png", *frames]]


def _disparities(bundle: ModelBundle, images: list[np.ndarray]) -> np.ndarray:
    est = DepthEstimator(bundle)
    return np.stack([est.disparity_fraction(i) for i in images])


def _poses(bundle: ModelBundle, images: list[np.ndarray]) -> np.ndarray:
    meta = bundle.pose.metadata
    x = [to_network_input(i, meta.input_height, meta.input_width) for i in images[1:4]]
    return bundle.pose.run(np.concatenate([x[1], x[0], x[2]], axis=1))["poses"][0]  # target first


@pytest.fixture(scope="module")
def reference() -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    images = _images()
    ref = ModelBundle.load(None, backend="onnxruntime", precision="fp32")
    return images, _disparities(ref, images), _poses(ref, images)


COMBOS = [("onnxruntime", "int8"),
          pytest.param("openvino", "fp32", marks=needs_openvino),
          pytest.param("openvino", "bf16", marks=needs_openvino),
          pytest.param("openvino", "int8", marks=needs_openvino)]


@pytest.mark.parametrize(("backend", "precision"), COMBOS)
def test_depth_agrees_with_onnxruntime_fp32(backend: str, precision: str, reference) -> None:
    images, d_ref, _ = reference
    bundle = ModelBundle.load(None, need=("disp",), backend=backend, precision=precision, threads=2)
    assert (bundle.disp.backend, bundle.disp.precision) == (backend, precision)
    assert bundle.disp.path.name == ("disp_int8.onnx" if precision == "int8" else "disp.onnx")
    rel = np.abs(_disparities(bundle, images) - d_ref) / d_ref
    mean_tol, tail_tol = DISP_TOL[precision]
    tail = np.percentile(rel, 99.9)
    assert rel.mean() <= mean_tol and tail <= tail_tol, (rel.mean(), tail, rel.max())
    if precision == "int8" or (precision == "bf16" and NATIVE_BF16):  # the precision really changes the arithmetic
        assert rel.mean() > 1e-5


@pytest.mark.parametrize(("backend", "precision"), [pytest.param("openvino", "fp32", marks=needs_openvino),
                                                    pytest.param("openvino", "bf16", marks=needs_openvino)])
def test_poses_agree_with_onnxruntime_fp32(backend: str, precision: str, reference) -> None:
    images, _, p_ref = reference
    bundle = ModelBundle.load(None, need=("pose",), backend=backend, precision=precision, threads=2)
    diff = np.abs(_poses(bundle, images) - p_ref)
    step = float(np.linalg.norm(p_ref[:, :3], axis=1).min())
    if precision == "fp32":
        assert diff.max() <= 1e-5
    else:
        assert diff[:, :3].max() <= 0.01 * step and diff[:, 3:].max() <= 1e-3, diff
        if NATIVE_BF16:
            assert diff.max() > 1e-6  # bf16 really ran


@needs_openvino
def test_openvino_reads_the_same_metadata_and_threads(tiny_model_dir: Path) -> None:
    b = ModelBundle.load(tiny_model_dir, threads=1, backend="openvino", precision="fp32")
    ort = ModelBundle.load(tiny_model_dir, threads=1, backend="onnxruntime", precision="fp32")
    assert b.disp.metadata == ort.disp.metadata and b.pose.metadata == ort.pose.metadata
    assert b.disp.output_names == ("disp",) and b.pose.input_name == "snippet"
    compiled = b.disp.session._request.get_compiled_model()
    assert int(compiled.get_property("INFERENCE_NUM_THREADS")) == 1
    assert "float32" in str(compiled.get_property("INFERENCE_PRECISION_HINT"))


@needs_openvino
def test_openvino_pins_threads_only_for_a_session_of_every_core(tiny_model_dir: Path) -> None:
    """A session of fewer threads than cores shares the machine with others (Ray actors, runs side by
    side): unpinned, so that several such processes are not put on the same cores."""
    cores = default_threads()
    for threads, pinned in ((cores, True), (max(1, cores - 1), cores == 1)):
        b = ModelBundle.load(tiny_model_dir, need=("disp",), threads=threads, backend="openvino", precision="fp32")
        assert b.disp.session._request.get_compiled_model().get_property("ENABLE_CPU_PINNING") is pinned


@needs_openvino
def test_openvino_takes_the_pose_input_channels_last(tiny_model_dir: Path) -> None:
    """OpenVINO's pose session takes NHWC natively (no copy in front of the network); every session
    answers the same for the same snippet whichever layout it is handed, and prepare() gives the
    layout its session takes."""
    from undemon.runtime.motion import PoseNetSource

    ov = ModelBundle.load(tiny_model_dir, threads=1, backend="openvino", precision="fp32")
    ort = ModelBundle.load(tiny_model_dir, threads=1, backend="onnxruntime", precision="fp32")
    assert ov.pose.channels_last and not ov.disp.channels_last and not ort.pose.channels_last
    assert list(ov.pose.session.input_shape) == list(ort.pose.session.input_shape)  # the graph's NCHW
    rng = np.random.default_rng(0)
    x = rng.random(tuple(int(d) for d in ort.pose.session.input_shape), dtype=np.float32)  # [1, 3n, H, W]
    x_nhwc = np.ascontiguousarray(x.transpose(0, 2, 3, 1))
    want = ort.pose.run(x)["poses"]
    for model in (ov.pose, ort.pose):
        np.testing.assert_allclose(model.run(x)["poses"], want, atol=1e-5)
        np.testing.assert_allclose(model.run_channels_last(x_nhwc)["poses"], want, atol=1e-5)
    frame = (rng.random((60, 200, 3)) * 255).astype(np.uint8)
    h, w = ov.pose.metadata.input_height, ov.pose.metadata.input_width
    on_ov, on_ort = PoseNetSource(ov).prepare(frame), PoseNetSource(ort).prepare(frame)
    assert on_ov.shape == (h, w, 3) and on_ort.shape == (3, h, w)
    np.testing.assert_array_equal(on_ov, on_ort.transpose(1, 2, 0))


def test_cli_runs_with_onnxruntime_alone(tmp_path: Path) -> None:
    """A real process where openvino cannot be imported: auto falls back to onnxruntime, and
    --backend openvino is a clear error."""
    env = blocking_env(tmp_path / "block", "openvino")
    cmd = [sys.executable, "-m", "undemon.cli.infer", "depth", str(SAMPLES / "street.png"), "--out",
           str(tmp_path / "out"), "--threads", "1"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=180)
    assert proc.returncode == 0, proc.stderr
    first = proc.stderr.splitlines()[0]
    assert first.startswith("backend: onnxruntime, precision: int8") and "openvino not installed" in first
    assert np.load(tmp_path / "out" / "street_depth.npy").shape == (375, 1242)
    check = subprocess.run([sys.executable, "-c", "import openvino"], capture_output=True, text=True, env=env)
    assert check.returncode != 0 and "blocked" in check.stderr
    bad = subprocess.run(cmd + ["--backend", "openvino"], capture_output=True, text=True, env=env, timeout=180)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1].startswith("error: --backend openvino: the openvino package is not")


def test_default_model_folder_has_the_files_auto_needs() -> None:
    folder = default_model_dir()
    assert (folder / "disp.onnx").is_file() and (folder / "disp_int8.onnx").is_file()
