"""Fuzz-style inputs for ``undemon-infer depth``: random bytes, PNG / JPEG magic followed by
garbage, real PNGs and JPEGs truncated at random offsets, real PNGs with random bytes changed.

Most cases go through the library path in-process (``read_image``, what the CLI calls): each must
raise BadInputError with a one-line message naming the file, nothing else, and nothing may reach
the process's stderr (fd 2: libpng and OpenCV print there). A handful go through the CLI runner:
exit code 2, one ``error:`` line naming the file, no traceback, no output file.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from undemon.cli.infer import main as infer_main
from undemon.errors import BadInputError
from undemon.runtime.image import read_image

SEED = 20240607


def _real_images() -> tuple[bytes, bytes]:
    rng = np.random.default_rng(1)
    image = cv2.resize(rng.integers(0, 256, (12, 16, 3), dtype=np.uint8), (96, 72))
    return cv2.imencode(".png", image)[1].tobytes(), cv2.imencode(".jpg", image)[1].tobytes()


def fuzz_cases(seed: int = SEED) -> list[tuple[str, bytes]]:
    """(kind, bytes) of every case; none of them is a decodable image."""
    rng = np.random.default_rng(seed)
    png, jpg = _real_images()

    def garbage(n: int) -> bytes:
        return rng.integers(0, 256, n, dtype=np.uint8).tobytes()

    cases = [("random", garbage(int(rng.integers(0, 3000)))) for _ in range(80)]
    cases += [("png magic", b"\x89PNG\r\n\x1a\n" + garbage(int(rng.integers(0, 3000)))) for _ in range(60)]
    cases += [("png header", png[:33] + garbage(int(rng.integers(0, 3000)))) for _ in range(30)]  # valid IHDR
    cases += [("jpeg magic", b"\xff\xd8\xff" + garbage(int(rng.integers(0, 3000)))) for _ in range(60)]
    cases += [("truncated png", png[:int(rng.integers(0, len(png)))]) for _ in range(80)]
    cases += [("truncated jpeg", jpg[:int(rng.integers(0, len(jpg) - 2))]) for _ in range(40)]
    for _ in range(50):  # a few bytes changed anywhere after the signature: length, type, data or CRC
        data = bytearray(png)
        for pos in rng.integers(8, len(png), int(rng.integers(1, 4))):
            data[pos] ^= int(rng.integers(1, 256))
        cases.append(("changed png", bytes(data)))
    return cases


def test_cases_are_what_they_claim(tmp_path: Path) -> None:
    png, jpg = _real_images()
    for name, data in (("seed.png", png), ("seed.jpg", jpg)):  # the images the cases are cut from do decode
        (tmp_path / name).write_bytes(data)
        assert read_image(tmp_path / name).shape == (72, 96, 3)
    kinds = [k for k, _ in fuzz_cases()]
    assert len(kinds) == 400 and len(set(kinds)) == 7
    assert fuzz_cases() == fuzz_cases()  # deterministic


def test_library_path_refuses_every_case_with_one_line_and_silent_stderr(tmp_path: Path,
                                                                         capfd: pytest.CaptureFixture) -> None:
    failures = []
    for i, (kind, data) in enumerate(fuzz_cases()):
        path = tmp_path / f"case{i:03d}.png"
        path.write_bytes(data)
        try:
            image = read_image(path)
        except BadInputError as exc:
            message = str(exc)
            if "\n" in message or not message.startswith(f"{path}: "):
                failures.append((i, kind, message))
        except Exception as exc:  # noqa: BLE001 - anything else is a failure of the test
            failures.append((i, kind, f"{type(exc).__name__}: {exc}"))
        else:
            failures.append((i, kind, f"decoded to {image.shape}"))
    assert failures == []
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""  # libpng / OpenCV printed nothing


@pytest.mark.parametrize("index", [0, 85, 150, 200, 260, 330, 380])
def test_cli_runner_exit_2_one_line_no_output(index: int, tiny_model_dir: Path, tmp_path: Path) -> None:
    kind, data = fuzz_cases()[index]
    image = tmp_path / "in" / f"fuzz{index}.png"
    image.parent.mkdir()
    image.write_bytes(data)
    out = tmp_path / "out"
    res = CliRunner().invoke(infer_main, ["depth", str(image.parent), "--out", str(out), "--model",
                                          str(tiny_model_dir)])
    assert res.exit_code == 2, (kind, res.output)
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and str(image) in errors[0], (kind, res.output)
    assert "Traceback" not in res.output and isinstance(res.exception, SystemExit)
    assert not out.exists()  # no output folder: no file, not even a temporary one


def test_stderr_capture_sees_libpng(capfd: pytest.CaptureFixture) -> None:
    """The control for the silent-stderr check: OpenCV alone on a corrupt PNG does print on fd 2."""
    png = bytearray(_real_images()[0])
    png[100] ^= 0xFF  # inside the image data: a CRC error
    assert cv2.imdecode(np.frombuffer(bytes(png), np.uint8), cv2.IMREAD_UNCHANGED) is None
    assert "libpng error" in capfd.readouterr().err
