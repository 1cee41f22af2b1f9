"""OpenVINO's compiled-network cache (``undemon.runtime.compile_cache``): the folder from the
environment, none where it is turned off or cannot be written, and a cached load that gives the
same outputs, to the bit, as a compile from the file (real OpenVINO sessions of the bundled model)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from undemon.runtime import backends
from undemon.runtime.backends import OpenVinoSession, openvino_available
from undemon.runtime.bundle import default_model_dir
from undemon.runtime.compile_cache import CACHE_ENV, compile_cache_dir


@pytest.fixture
def fresh_core() -> Iterator[None]:
    """OpenVINO's core made anew for the test and after it (it reads the cache folder when made)."""
    backends._ov_core.cache_clear()
    yield
    backends._ov_core.cache_clear()


def test_the_folder_comes_from_the_environment_and_is_made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache" / "ov"))
    assert compile_cache_dir() == tmp_path / "cache" / "ov"
    assert (tmp_path / "cache" / "ov").is_dir()


def test_the_default_folder_is_under_the_user_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compile_cache_dir() == tmp_path / "undemon" / "openvino"


def test_empty_or_unusable_is_no_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(CACHE_ENV, "")
    assert compile_cache_dir() is None
    (tmp_path / "a_file").write_text("not a folder")
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "a_file" / "cache"))
    assert compile_cache_dir() is None


@pytest.mark.skipif(not openvino_available(), reason="openvino is not installed")
def test_a_cached_load_gives_the_compiled_outputs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  fresh_core: None) -> None:
    model = default_model_dir() / "disp_int8.onnx"
    x = np.random.default_rng(0).random((1, 3, 128, 256), dtype=np.float32)
    monkeypatch.setenv(CACHE_ENV, "")
    reference = OpenVinoSession(model, "int8", threads=1).run(x)
    backends._ov_core.cache_clear()
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    first = OpenVinoSession(model, "int8", threads=1).run(x)  # compiles and writes the cache
    assert list(tmp_path.iterdir()), "no compiled network was written to the cache"
    backends._ov_core.cache_clear()
    cached = OpenVinoSession(model, "int8", threads=1).run(x)  # a new core: reads the cache
    for a, b, c in zip(reference, first, cached):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
