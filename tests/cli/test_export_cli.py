"""`undemon-export` through click: files, notes, errors with exit codes, help."""

from __future__ import annotations

from pathlib import Path

import onnx
from click.testing import CliRunner

from undemon.cli.export import main


def _run(*args: object) -> object:
    return CliRunner().invoke(main, [str(a) for a in args])


def test_export_writes_the_model_folder(tiny_checkpoint: Path, tmp_path: Path) -> None:
    res = _run(tiny_checkpoint, "--out", tmp_path / "m", "--with-right")
    assert res.exit_code == 0, res.output
    assert "exported disp.onnx, pose.onnx, model.json" in res.output and "onnxruntime == torch" in res.output
    model = onnx.load(str(tmp_path / "m" / "disp.onnx"))
    assert [o.name for o in model.graph.output] == ["disp", "disp_right"]
    assert {p.key for p in model.metadata_props} >= {"kind", "checkpoint_sha256", "baseline_m", "fx_px"}


def test_export_errors(tiny_checkpoint: Path, tmp_path: Path) -> None:
    (tmp_path / "junk.pt").write_bytes(b"\x00" * 10)
    res = _run(tmp_path / "junk.pt", "--out", tmp_path / "a")
    assert res.exit_code == 2 and "junk.pt" in res.output and "Traceback" not in res.output
    res = _run(tmp_path / "none.pt", "--out", tmp_path / "a")
    assert res.exit_code == 2 and "checkpoint not found" in res.output
    res = _run(tiny_checkpoint, "--out", tmp_path / "a", "--width", 300)
    assert res.exit_code == 2 and "multiples of 128" in res.output
    (tmp_path / "file").write_text("x")
    res = _run(tiny_checkpoint, "--out", tmp_path / "file" / "sub")
    assert res.exit_code == 3 and "cannot be written" in res.output
    (tmp_path / "text.png").write_text("not an image")
    res = _run(tiny_checkpoint, "--out", tmp_path / "b", "--check-image", tmp_path / "text.png")
    assert res.exit_code == 2 and "text.png: not a readable image" in res.output
    assert not (tmp_path / "b" / "disp.onnx").exists()


def test_help_has_examples() -> None:
    res = _run("--help")
    assert res.exit_code == 0 and "Examples:" in res.output and "undemon-export" in res.output
