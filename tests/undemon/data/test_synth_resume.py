"""``generate(..., resume=True)``: an interrupted render finished gives the bytes of one uninterrupted render."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tree_digest import tree_digest
from undemon.data.synth import generate
from undemon.data.synth.resume import RECORD
from undemon.errors import BadInputError

K, N, H, W = 3, 3, 32, 64


def _interrupted(root: Path, layout: str, stop_after: int, **kwargs) -> None:
    """Render, raising KeyboardInterrupt (as Ctrl-C would) once ``stop_after`` frames are done."""
    def progress(done: int, _total: int) -> None:
        if done == stop_after:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate(root, layout=layout, sequences=K, frames=N, height=H, width=W, seed=5, progress=progress, **kwargs)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory) -> dict[str, dict[str, str]]:
    """Digests of uninterrupted renders, by layout."""
    digests = {}
    for layout in ("raw", "both", "plain"):
        root = tmp_path_factory.mktemp("fresh") / layout
        generate(root, layout=layout, sequences=K, frames=N, height=H, width=W, seed=5)
        digests[layout] = tree_digest(root)
    return digests


@pytest.mark.parametrize("layout", ["raw", "both", "plain"])
def test_resume_after_interrupt_gives_the_uninterrupted_bytes(tmp_path: Path, fresh, layout: str) -> None:
    root = tmp_path / "data"
    _interrupted(root, layout, stop_after=N + 1)  # drive 0 finished, one frame of drive 1 written
    assert not (root / "synth.json").exists()
    calls = []
    summary = generate(root, layout=layout, sequences=K, frames=N, height=H, width=W, seed=5, resume=True,
                       progress=lambda done, total: calls.append(done))
    assert summary.kept == 1
    assert calls[0] == N and calls[-1] == K * N  # the kept drive counts as done at once
    assert tree_digest(root) == fresh[layout]
    assert not (root / RECORD).exists()


def test_resume_keeps_finished_drives_without_rendering_them(tmp_path: Path) -> None:
    root = tmp_path / "data"
    _interrupted(root, "raw", stop_after=2 * N + 1)  # drives 0 and 1 finished
    drive0 = root / "2000_01_01" / "2000_01_01_drive_0000_sync" / "image_02" / "data" / f"{0:010d}.png"
    before = drive0.stat().st_mtime_ns
    summary = generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5, resume=True)
    assert summary.kept == 2 and drive0.stat().st_mtime_ns == before


def test_resume_of_a_finished_render_keeps_every_drive(tmp_path: Path, fresh) -> None:
    root = tmp_path / "data"
    generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5)
    summary = generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5, resume=True)
    assert summary.kept == K and summary.resumed_complete
    assert tree_digest(root) == fresh["raw"]
    assert json.loads((root / "synth.json").read_text())["sequences"] == K


def test_resume_extends_a_complete_render(tmp_path: Path, fresh) -> None:
    """A complete render of fewer drives, resumed with more: its drives kept, the others rendered,
    the bytes of one render of them all."""
    root = tmp_path / "data"
    generate(root, layout="raw", sequences=K - 1, frames=N, height=H, width=W, seed=5)
    summary = generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5, resume=True)
    assert summary.kept == K - 1 and summary.resumed_complete
    assert tree_digest(root) == fresh["raw"]


def test_resume_with_fewer_drives_is_refused(tmp_path: Path, fresh) -> None:
    """Fewer drives than a complete render holds, or than an interrupted one was asked for: refused
    (the extra drives would stay beside a record that does not list them), the folder untouched."""
    root = tmp_path / "data"
    generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5)
    with pytest.raises(BadInputError, match=f"cannot resume with --sequences {K - 1}: the complete render there "
                                            f"holds {K} drives"):
        generate(root, layout="raw", sequences=K - 1, frames=N, height=H, width=W, seed=5, resume=True)
    assert tree_digest(root) == fresh["raw"]
    other = tmp_path / "interrupted"
    _interrupted(other, "raw", stop_after=N + 1)
    assert not (other / "synth.json").exists()
    with pytest.raises(BadInputError, match=f"cannot resume with --sequences 1: the interrupted render there was "
                                            f"of {K} drives"):
        generate(other, layout="raw", sequences=1, frames=N, height=H, width=W, seed=5, resume=True)


def test_a_partial_drive_is_rendered_again(tmp_path: Path, fresh) -> None:
    root = tmp_path / "data"
    _interrupted(root, "raw", stop_after=N + 2)
    drive1 = root / "2000_01_01" / "2000_01_01_drive_0001_sync"
    assert (drive1 / "image_02" / "data" / f"{0:010d}.png").is_file() and not (drive1 / "poses.txt").exists()
    generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5, resume=True)
    assert tree_digest(root) == fresh["raw"]


@pytest.mark.parametrize("change, word", [({"seed": 6}, "seed"), ({"height": 40}, "height"),
                                          ({"preset": "train-close"}, "preset"), ({"layout": "both"}, "layout")])
def test_resume_with_other_settings_is_refused(tmp_path: Path, change: dict, word: str) -> None:
    root = tmp_path / "data"
    _interrupted(root, "raw", stop_after=N + 1)
    options = {"layout": "raw", "sequences": K, "frames": N, "height": H, "width": W, "seed": 5} | change
    with pytest.raises(BadInputError, match=f"cannot resume: rendered with {word}"):
        generate(root, resume=True, **options)


def test_resume_into_drives_without_a_record_is_refused(tmp_path: Path) -> None:
    root = tmp_path / "data"
    generate(root, layout="raw", sequences=1, frames=N, height=H, width=W, seed=5)
    (root / "synth.json").unlink()
    with pytest.raises(BadInputError, match="no record"):
        generate(root, layout="raw", sequences=1, frames=N, height=H, width=W, seed=5, resume=True)


def test_resume_into_a_new_folder_renders_everything(tmp_path: Path, fresh) -> None:
    root = tmp_path / "new"
    summary = generate(root, layout="raw", sequences=K, frames=N, height=H, width=W, seed=5, resume=True)
    assert summary.kept == 0 and tree_digest(root) == fresh["raw"]
