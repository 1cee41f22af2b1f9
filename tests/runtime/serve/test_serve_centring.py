"""``undemon-serve --centre-principal-point`` says when the pose network's frames are left as they are."""

from __future__ import annotations

from pathlib import Path

import torch

from serve_process import start_server
from undemon.export import export_checkpoint
from undemon.train.checkpoint import load_checkpoint

NOTE = "trained with the flip about the principal point"


def test_a_principal_point_flip_model_gets_the_note_and_a_centre_flip_model_none(tiny_checkpoint: Path,
                                                                                 tiny_model_dir: Path,
                                                                                 tmp_path: Path) -> None:
    state = load_checkpoint(tiny_checkpoint)
    state["config"]["flip_about"] = "principal-point"
    torch.save(state, tmp_path / "pp.pt")
    export_checkpoint(tmp_path / "pp.pt", tmp_path / "pp")
    for model, noted in ((tmp_path / "pp", True), (tiny_model_dir, False)):
        server = start_server("--workers", "1", "--model", str(model), "--centre-principal-point")
        assert server.json("GET", "/healthz")[0] == 200
        code, err = server.stop(timeout=30)
        assert (NOTE in "".join(server.lines) + err) is noted, (model, server.lines, err)
