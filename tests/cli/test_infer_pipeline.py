"""`undemon-infer depth` with its prefetch / writer threads: interrupted and failing runs end cleanly."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from undemon.atomic import is_temp_file
from undemon.cli.infer import main


def default_sigint() -> None:
    """A run started in the background (CI under `cmd &`) inherits SIGINT ignored; a user's
    terminal delivers it. Give the child the terminal's disposition so Ctrl-C is what we test."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


H, W = 375, 1242
N_IMAGES = 80
SUFFIXES = ("_depth.npy", "_disp.jpg")  # the default --save


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``N_IMAGES`` KITTI-sized PNGs (one image's bytes under many names: cheap to make)."""
    root = tmp_path_factory.mktemp("frames")
    rng = np.random.default_rng(0)
    image = cv2.resize(rng.integers(0, 256, (H // 8, W // 8, 3), dtype=np.uint8), (W, H))
    data = cv2.imencode(".png", image)[1].tobytes()
    for i in range(N_IMAGES):
        (root / f"{i:06d}.png").write_bytes(data)
    return root


def _complete_sets(out: Path) -> list[str]:
    """Stems whose three outputs all exist; asserts no stem has only some and every file parses."""
    assert not [p.name for p in out.iterdir() if is_temp_file(p)], "temporary files left behind"
    stems = {p.name.split("_")[0] for p in out.iterdir() if not p.name.startswith(".")}
    for stem in stems:
        present = [(out / f"{stem}{s}").is_file() for s in SUFFIXES]
        assert all(present), f"{stem}: only some outputs: {present}"
        assert np.load(out / f"{stem}_depth.npy").shape == (H, W)
        assert cv2.imread(str(out / f"{stem}_disp.jpg")).shape == (H, W, 3)
    return sorted(stems)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_mid_run_leaves_only_complete_outputs(folder: Path, tiny_model_dir: Path, tmp_path: Path,
                                                     signum: int) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "undemon.cli.infer", "depth", str(folder), "--out", str(out),
                             "--model", str(tiny_model_dir), "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("*_disp.jpg")) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode in (130, 128 + signum), stderr
    assert stderr.rstrip().splitlines()[-1].startswith("interrupted") and "Traceback" not in stderr
    done = _complete_sets(out)
    assert 1 <= len(done) < N_IMAGES  # stopped mid-run, after some complete images
    assert done == [f"{i:06d}" for i in range(len(done))]  # written in order


def test_write_error_names_the_file_and_keeps_earlier_outputs(folder: Path, tiny_model_dir: Path,
                                                              tmp_path: Path) -> None:
    inputs = tmp_path / "in"
    inputs.mkdir()
    for i in range(6):
        (inputs / f"{i:06d}.png").write_bytes((folder / "000000.png").read_bytes())
    out = tmp_path / "out"
    (out / "000003_disp.jpg").mkdir(parents=True)  # a folder where an output file must go
    res = CliRunner().invoke(main, ["depth", str(inputs), "--out", str(out), "--model", str(tiny_model_dir)])
    assert res.exit_code == 3, res.output
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "000003.png" in errors[0] and "000003_disp.jpg" in errors[0]
    assert "Traceback" not in res.output
    (out / "000003_disp.jpg").rmdir()
    (out / "000003_depth.npy").unlink()  # written before the failing file; complete on its own
    assert _complete_sets(out) == ["000000", "000001", "000002"]  # later images were not written
